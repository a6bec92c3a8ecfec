#include "perception/tracker/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "idl/config/world.pb.h"

namespace brids::perception {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A beetle seen from above is about twice as long as wide; an ArUco marker of a robot not yet
// tracked (so not masked) is a dark square of similar area at 50 mm. Without a prediction the
// beetle is only acquired from a blob at least this elongated (axis ratio of its moments).
constexpr double kMinAcquireElongation = 1.35;

double Elongation(const cv::Mat& blob) {
  const cv::Moments m = cv::moments(blob, true);
  const double a = m.mu20;
  const double c = m.mu02;
  const double b = m.mu11;
  const double root = std::sqrt((a - c) * (a - c) + 4 * b * b);
  const double small = (a + c - root) / 2;
  return small > 0 ? std::sqrt(((a + c + root) / 2) / small) : kNaN;
}

// A marker confirmed on its predicted quad: at most this many of its code bits wrong, and
// every other configured marker's code (any rotation) and its own other rotations at least
// kPredictedCodeMargin bits further; at most kPredictedBorderErrors of the border cells
// light (a touching neighbour may cover a corner); the code's dark and light cells at least
// kPredictedMinContrast grey levels apart.
constexpr int kPredictedMaxBitErrors = 1;
constexpr int kPredictedCodeMargin = 2;
constexpr int kPredictedBorderErrors = 2;
constexpr double kPredictedMinContrast = 30.0;
// A robot read by its code on a quad is read on its prediction first for this many frames in a
// row (less one), then the detector's window is tried again.
constexpr int kCodeFirstFrames = 10;
constexpr int kCellPx = 6;  // resolution of a cell when a quad is read (and of the aligned model)
constexpr int kAlignIterations = 30;  // Gauss-Newton steps of the alignment, at most
constexpr int kModelCellPx = 4;       // the aligned model of a marker: pixels a cell
// The aligned quad: its corners at most this far from the prediction, its correlation with
// the marker's appearance at least this.
constexpr double kMaxCornerShiftPx = 4.0;
constexpr double kPredictedMinCorrelation = 0.8;
// A tracked robot's detection whose world quad's sides or diagonals differ by more than this
// fraction of their mean is not trusted (whatever its size: a wrong marker_size_mm is warned
// about, not taken for distortion): its code is read on the predicted quad, or on the
// detected quad realigned (dropping it when the prediction failed left only the prediction,
// 33 mm off for a robot turning in the perception loop), and it is dropped when neither
// confirms it (touching markers' merged contours).
constexpr double kMaxShapeError = 0.05;
// A beetle pose this far outside the arena (mm) is not a beetle.
constexpr double kArenaMarginMm = 30.0;
// Markers measured before the marker-size check is made.
constexpr std::size_t kMarkerSizeSamples = 50;

int Hamming(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

int OddAtLeast3(double v) {
  int n = std::max(3, static_cast<int>(std::lround(v)));
  return n % 2 == 0 ? n + 1 : n;
}

// Heading of a marker from its world corners (clockwise from the marker's top-left as seen
// from above): top edge direction, averaged over all four edges.
double MarkerHeading(const std::array<Vec2, 4>& c) {
  const Vec2 fwd = (c[0] - c[3]) + (c[1] - c[2]);
  const Vec2 right = (c[1] - c[0]) + (c[2] - c[3]);
  const Vec2 h = fwd + Vec2(-right.y(), right.x());
  return WrapTwoPi(std::atan2(h.y(), h.x()));
}

}  // namespace

Tracker::Tracker(const config::Perception& config, ArenaGeometry geometry)
    : Tracker(config, std::move(geometry),
              Vec2(config::Arena().width_mm(), config::Arena().height_mm())) {}

Tracker::Tracker(const config::Perception& config, ArenaGeometry geometry, Vec2 arena_mm)
    : config_(config), geometry_(std::move(geometry)), arena_mm_(std::move(arena_mm)) {
  if (config_.markers_size() == 0) {
    for (std::uint32_t i = 1; i <= config_.default_robot_count(); ++i) {
      marker_to_robot_[static_cast<int>(i)] = i;
    }
  }
  std::set<std::uint32_t> robot_ids;
  for (int i = 0; i < config_.markers_size(); ++i) {
    const auto& m = config_.markers(i);
    const std::string where = "perception.markers[" + std::to_string(i) + "]";
    if (!marker_to_robot_.emplace(static_cast<int>(m.marker_id()), m.robot_id()).second) {
      throw std::invalid_argument(where + ".marker_id: marker " + std::to_string(m.marker_id()) +
                                  " is mapped twice");
    }
    if (!robot_ids.insert(m.robot_id()).second) {
      throw std::invalid_argument(where + ".robot_id: robot " + std::to_string(m.robot_id()) +
                                  " has two markers");
    }
  }
  if (config_.beetle().enabled() && robot_ids.count(config_.beetle().entity_id()) != 0) {
    throw std::invalid_argument("perception.beetle.entity_id: collides with a robot id");
  }

  // Each configured marker's inner code bits, as DrawMarker draws them (row 0 at the marker's
  // top edge), for reading a marker on its predicted quad.
  const std::string dictionary =
      config::ArucoDetector::Dictionary_Name(config_.aruco().dictionary());
  code_bits_ = aruco::MarkerBits(dictionary);
  for (const auto& [marker, robot] : marker_to_robot_) {
    const cv::Mat cells = aruco::DrawMarker(marker, code_bits_ + 2, dictionary);
    codes_[marker] = cells(cv::Rect(1, 1, code_bits_, code_bits_)) > 127;
    models_.emplace(marker,
                    MarkerModels{MarkerModel(cells > 127, kModelCellPx, kModelCellPx / 2),
                                 MarkerModel(cells > 127, kModelCellPx, kModelCellPx / 2,
                                             MarkerModel::Surround::kUnknown)});
  }

  // Expected marker size in pixels at the image centre, and the floor scale there.
  const cv::Size size = geometry_.camera.intrinsics().image_size;
  const cv::Point2d centre((size.width - 1) / 2.0, (size.height - 1) / 2.0);
  const Vec2 wc = geometry_.PixelToMarkerPlane(centre);
  const double side = config_.aruco().marker_size_mm();
  expected_marker_px_ =
      cv::norm(geometry_.MarkerPlaneToPixel(wc + Vec2(side, 0)) - geometry_.MarkerPlaneToPixel(wc));
  floor_mm_per_px_ =
      (geometry_.PixelToFloor(centre + cv::Point2d(10, 0)) - geometry_.PixelToFloor(centre))
          .norm() /
      10.0;
  // The closing that gives the local floor brightness is wider than the largest insect.
  closing_px_ =
      static_cast<int>(std::ceil(std::sqrt(config_.beetle().max_area_mm2()) / floor_mm_per_px_));

  const auto& a = config_.aruco();
  const int thresh = a.threshold_window_px() > 0 ? OddAtLeast3(a.threshold_window_px())
                                                 : OddAtLeast3(expected_marker_px_ / 3.0);
  aruco::DetectorTuning full;
  full.dictionary = config::ArucoDetector::Dictionary_Name(a.dictionary());
  full.threshold_window_min = thresh;
  full.threshold_window_max = thresh;
  full.threshold_window_step = 10;
  const double perimeter_px = 4.0 * expected_marker_px_;
  const double longest = std::max(size.width, size.height);
  full.min_perimeter_rate = 0.6 * perimeter_px / longest;
  full.max_perimeter_rate = 1.6 * perimeter_px / longest;
  full.subpixel = a.subpixel_refinement();
  full.refine_window = static_cast<int>(a.refine_window_px());
  // Bits read at 8 px a cell instead of OpenCV's 4: fewer rejected candidates at ~21 px markers
  // (full-frame detection of 300 rendered 50 mm markers: 295 -> 298 found), none lost at 30 px.
  full.perspective_px_per_cell = 8;
  full_detector_ = std::make_unique<aruco::Detector>(full);
  aruco::DetectorTuning window = full;
  const double window_px = a.window_scale() * expected_marker_px_ * 1.3;
  window.min_perimeter_rate = 0.6 * perimeter_px / window_px;
  window.max_perimeter_rate = 4.0;
  window_detector_ = std::make_unique<aruco::Detector>(window);
  // The same window at twice the resolution: the perimeter rates hold, pixel sizes double.
  aruco::DetectorTuning up = window;
  up.threshold_window_min = OddAtLeast3(2.0 * thresh);
  up.threshold_window_max = up.threshold_window_min;
  up.refine_window = 2 * window.refine_window;
  upsampled_detector_ = std::make_unique<aruco::Detector>(up);
}

void Tracker::Update(Filter& f, const Vec2& z, double theta, double quality, double t) const {
  const double alpha = config_.filter().position_gain();
  const double beta = config_.filter().velocity_gain();
  if (!f.initialised || t - f.last_seen > config_.filter().lost_timeout_s()) {
    f.initialised = true;
    f.position = z;
    f.velocity = Vec2::Zero();
  } else {
    const double dt = t - f.last_time;
    const Vec2 predicted = f.PredictAt(t);
    const Vec2 residual = z - predicted;
    f.position = predicted + alpha * residual;
    if (dt > 0) f.velocity += beta * residual / dt;
  }
  f.theta = theta;
  f.last_time = t;
  f.last_seen = t;
  f.quality = quality;
}

TrackedPose Tracker::Report(const Filter& f, std::uint32_t id, EntityKind kind, double t) const {
  TrackedPose p;
  p.entity_id = id;
  p.kind = kind;
  const double age = t - f.last_seen;
  const double timeout = config_.filter().lost_timeout_s();
  if (age > timeout) {
    p.state = TrackState::kLost;
    p.pose.position = {kNaN, kNaN};
    p.pose.theta = kNaN;
    p.quality = 0.0;
  } else if (age <= 0.0) {
    p.state = TrackState::kMeasured;
    p.pose.position = f.position;
    p.pose.theta = f.theta;
    p.quality = f.quality;
  } else {
    p.state = TrackState::kPredicted;
    p.pose.position = f.PredictAt(t);
    p.pose.theta = f.theta;
    p.quality = f.quality * (1.0 - age / timeout);
  }
  return p;
}

FrameResult Tracker::Track(const cv::Mat& frame, std::int64_t frame_index) {
  FrameResult result;
  result.frame_index = frame_index;
  ++stats_.frames;
  const double t = static_cast<double>(frame_index) / config_.source().fps();
  const cv::Size expected = geometry_.camera.intrinsics().image_size;
  std::string why;
  if (last_frame_ && frame_index <= *last_frame_) {
    result.cause = "frame index not increasing";
    why = "frame index does not increase (previous " + std::to_string(*last_frame_) + ")";
  } else if (frame.empty()) {
    result.cause = "empty frame";
    why = "empty or corrupt frame";
  } else if (frame.size() != expected) {
    result.cause = "wrong size";
    why = "frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
          ", calibration expects " + std::to_string(expected.width) + "x" +
          std::to_string(expected.height);
  } else if (frame.depth() != CV_8U || (frame.channels() != 1 && frame.channels() != 3)) {
    result.cause = "wrong type";
    why = "frame must be 8-bit grey or BGR, is " + std::to_string(8 * frame.elemSize1()) +
          "-bit with " + std::to_string(frame.channels()) + " channels";
  }
  if (!why.empty()) {
    ++stats_.rejected_frames;
    result.rejected = true;
    result.rejection = "frame " + std::to_string(frame_index) + ": " + why;
  } else {
    last_frame_ = frame_index;
    cv::Mat gray;
    if (frame.channels() == 3) {
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    } else {
      gray = frame;
    }
    unknown_now_.clear();
    DetectRobots(gray, t, frame_index);
    result.unknown_markers = unknown_now_;
    if (config_.beetle().enabled()) DetectBeetle(gray, t);
  }
  for (const auto& [marker, track] : robots_) {
    result.poses.push_back(Report(track.filter, track.robot_id, EntityKind::kRobot, t));
  }
  std::sort(result.poses.begin(), result.poses.end(),
            [](const TrackedPose& a, const TrackedPose& b) { return a.entity_id < b.entity_id; });
  if (config_.beetle().enabled() && beetle_.filter.initialised) {
    result.poses.push_back(
        Report(beetle_.filter, config_.beetle().entity_id(), EntityKind::kInsect, t));
  }
  for (const auto& p : result.poses) {
    const bool robot = p.kind == EntityKind::kRobot;
    auto& n = p.state == TrackState::kMeasured
                  ? (robot ? stats_.robot_measured : stats_.beetle_measured)
              : p.state == TrackState::kPredicted
                  ? (robot ? stats_.robot_predicted : stats_.beetle_predicted)
                  : (robot ? stats_.robot_lost : stats_.beetle_lost);
    ++n;
  }
  return result;
}

void Tracker::AddObservations(const std::vector<std::vector<cv::Point2f>>& corners,
                              const std::vector<int>& ids, const cv::Point2f& offset,
                              std::map<int, MarkerObservation>& found) {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (found.count(ids[i]) != 0) continue;
    if (marker_to_robot_.count(ids[i]) == 0) {
      if (std::find(unknown_now_.begin(), unknown_now_.end(), ids[i]) == unknown_now_.end()) {
        ++stats_.unknown_marker_detections;  // counted once a frame, never reported as a robot
        unknown_now_.push_back(ids[i]);
      }
      continue;
    }
    MarkerObservation obs{ids[i], corners[i]};
    for (auto& c : obs.corners) c += offset;
    found.emplace(ids[i], std::move(obs));
  }
}

void Tracker::DetectRobots(const cv::Mat& gray, double t, std::int64_t frame_index) {
  const auto& a = config_.aruco();
  const cv::Rect image(0, 0, gray.cols, gray.rows);
  std::map<int, MarkerObservation> found;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  bool window_missed = false;
  // A robot read by its code last frame (in contact: the detector missed or merged it) is read
  // on its predicted quad first, the detector's window skipped; every kCodeFirstFrames frames
  // the detector gets its chance again (its corners are the more precise).
  for (auto& [marker, track] : robots_) {
    track.measured_now = false;
    if (t - track.filter.last_seen > config_.filter().lost_timeout_s()) continue;
    if (track.code_read_frames <= 0 || track.code_read_frames % kCodeFirstFrames == 0) continue;
    if (auto obs = DecodeAtPrediction(gray, track, marker, t)) {
      found.emplace(marker, std::move(*obs));
      ++stats_.predicted_decodes;
    }
  }
  for (auto& [marker, track] : robots_) {
    if (t - track.filter.last_seen > config_.filter().lost_timeout_s()) continue;
    if (found.count(marker) != 0) continue;  // already seen in a neighbour's window
    const cv::Point2d centre = geometry_.MarkerPlaneToPixel(track.filter.PredictAt(t));
    const double side = a.window_scale() * std::max(track.marker_px, expected_marker_px_ * 0.8);
    const cv::Rect roi =
        cv::Rect(static_cast<int>(std::lround(centre.x - side / 2)),
                 static_cast<int>(std::lround(centre.y - side / 2)),
                 static_cast<int>(std::lround(side)), static_cast<int>(std::lround(side))) &
        image;
    ++stats_.window_searches;
    if (roi.width < 8 || roi.height < 8) {
      window_missed = true;
      continue;
    }
    window_detector_->Detect(gray(roi), corners, ids);
    AddObservations(corners, ids, cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y)),
                    found);
    if (found.count(marker) == 0) {
      // Second pass: bilinear 2x, so that a source pixel centre x is at 2x + 0.5.
      cv::Mat up;
      cv::resize(gray(roi), up, cv::Size(), 2.0, 2.0, cv::INTER_LINEAR);
      upsampled_detector_->Detect(up, corners, ids);
      for (auto& quad : corners) {
        for (auto& c : quad) c = c * 0.5F - cv::Point2f(0.25F, 0.25F);
      }
      AddObservations(corners, ids,
                      cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y)), found);
      if (found.count(marker) != 0) ++stats_.upsampled_hits;
    }
    if (found.count(marker) == 0) {
      // Third: the marker's own code on the quad its track predicts.
      if (auto obs = DecodeAtPrediction(gray, track, marker, t)) {
        found.emplace(marker, std::move(*obs));
        ++stats_.predicted_decodes;
      }
    }
    if (found.count(marker) != 0) {
      ++stats_.window_hits;
    } else {
      window_missed = true;
    }
  }
  bool all_tracked = true;
  for (const auto& [marker, robot] : marker_to_robot_) {
    const auto it = robots_.find(marker);
    if (it == robots_.end() ||
        t - it->second.filter.last_seen > config_.filter().lost_timeout_s()) {
      all_tracked = false;
      break;
    }
  }
  const bool scan_due = !all_tracked && frame_index - last_full_scan_ >=
                                            static_cast<std::int64_t>(a.full_scan_interval());
  if (window_missed || scan_due) {
    ++stats_.full_scans;
    last_full_scan_ = frame_index;
    full_detector_->Detect(gray, corners, ids);
    AddObservations(corners, ids, cv::Point2f(0, 0), found);
  }
  // A tracked robot's detection whose quad is not a square of the marker's size (contours of
  // touching markers merged) is replaced by its code read on the predicted quad, or dropped.
  for (auto f = found.begin(); f != found.end();) {
    const auto it = robots_.find(f->first);
    if (it != robots_.end() &&
        t - it->second.filter.last_seen <= config_.filter().lost_timeout_s() &&
        !f->second.code_read && !LooksSquare(f->second.corners, kMaxShapeError)) {
      // On the predicted quad, else on the detected one (a robot turning is where its
      // prediction is worst): its own code confirmed on a square of its size, or dropped.
      auto obs = DecodeAtPrediction(gray, it->second, f->first, t);
      if (!obs) obs = DecodeOnQuad(gray, f->first, f->second.corners);
      if (obs) {
        f->second = std::move(*obs);
        ++stats_.predicted_decodes;
      } else {
        f = found.erase(f);
        continue;
      }
    }
    ++f;
  }
  for (const auto& [marker, obs] : found) {
    auto it = robots_.find(marker);
    if (it == robots_.end()) {
      RobotTrack track;
      track.robot_id = marker_to_robot_.at(marker);
      it = robots_.emplace(marker, std::move(track)).first;
    }
    UpdateRobot(it->second, obs, t);
  }
}

std::vector<cv::Point2f> Tracker::PredictedCorners(const RobotTrack& track, double t) const {
  // The marker's corners on the marker plane, clockwise from its top-left as the detector
  // gives them: front-left, front-right, back-right, back-left.
  const Vec2 p = track.filter.PredictAt(t);
  const double half = config_.aruco().marker_size_mm() / 2.0;
  const Vec2 f = UnitVector(track.filter.theta) * half;
  const Vec2 l = UnitVector(track.filter.theta + kTwoPi / 4) * half;
  std::vector<cv::Point2f> px;
  for (const Vec2& c : {Vec2(p + f + l), Vec2(p + f - l), Vec2(p - f - l), Vec2(p - f + l)}) {
    const cv::Point2d q = geometry_.MarkerPlaneToPixel(c);
    px.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
  }
  return px;
}

std::optional<Tracker::MarkerObservation> Tracker::DecodeAtPrediction(const cv::Mat& gray,
                                                                      const RobotTrack& track,
                                                                      int marker, double t) const {
  return DecodeOnQuad(gray, marker, PredictedCorners(track, t));
}

std::optional<Tracker::MarkerObservation> Tracker::DecodeOnQuad(
    const cv::Mat& gray, int marker, std::vector<cv::Point2f> corners) const {
  const cv::Rect image(0, 0, gray.cols, gray.rows);
  const cv::Rect box = cv::boundingRect(corners);
  if ((box & image) != box) return std::nullopt;  // not wholly in view
  // The quad aligned locally with the marker's appearance (its code, border and a strip of the
  // white plate; the normalised correlation, a homography starting from the prediction).
  const int side = code_bits_ + 2;  // cells along a side, the black border included
  const int n = side * kCellPx;
  // The plate's model first (its outer edges are the most precise); when a neighbour's black
  // border touches this one's (no white between), the plate's strip there is dark, pulls that
  // edge outwards by a cell or more and the quad is refused: then the model of the inside only.
  auto align = [&](const MarkerModel& model) -> std::optional<MarkerModel::Alignment> {
    auto a = model.Align(gray, corners, kAlignIterations);
    if (!a || !(a->correlation >= kPredictedMinCorrelation)) return std::nullopt;
    for (std::size_t i = 0; i < 4; ++i) {
      if (!(cv::norm(a->corners[i] - corners[i]) <= kMaxCornerShiftPx)) return std::nullopt;
    }
    return a;
  };
  const MarkerModels& models = models_.at(marker);
  auto aligned = align(models.plate);
  if (!aligned) aligned = align(models.inside);
  if (!aligned) return std::nullopt;
  corners = aligned->corners;
  // The cells (border included) at kCellPx a cell; each cell's mean over its middle.
  const std::vector<cv::Point2f> grid{{0, 0},
                                      {static_cast<float>(n), 0},
                                      {static_cast<float>(n), static_cast<float>(n)},
                                      {0, static_cast<float>(n)}};
  cv::Mat patch;
  cv::warpPerspective(gray, patch, cv::getPerspectiveTransform(grid, corners), cv::Size(n, n),
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  cv::Mat cells(side, side, CV_64F);
  const int inset = kCellPx / 4;
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const cv::Rect cell(c * kCellPx + inset, r * kCellPx + inset, kCellPx - 2 * inset,
                          kCellPx - 2 * inset);
      cells.at<double>(r, c) = cv::mean(patch(cell))[0];
    }
  }
  // Dark/light split of the 36 cell means (Otsu on the means).
  std::vector<double> v(cells.begin<double>(), cells.end<double>());
  std::sort(v.begin(), v.end());
  double best_var = -1.0;
  double split = 0.0;
  double contrast = 0.0;
  for (std::size_t k = 1; k < v.size(); ++k) {
    double lo = 0.0;
    double hi = 0.0;
    for (std::size_t i = 0; i < k; ++i) lo += v[i];
    for (std::size_t i = k; i < v.size(); ++i) hi += v[i];
    lo /= static_cast<double>(k);
    hi /= static_cast<double>(v.size() - k);
    const double var = static_cast<double>(k * (v.size() - k)) * (hi - lo) * (hi - lo);
    if (var > best_var) {
      best_var = var;
      split = (v[k - 1] + v[k]) / 2.0;
      contrast = hi - lo;
    }
  }
  if (contrast < kPredictedMinContrast) return std::nullopt;
  int light_border = 0;
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      if ((r == 0 || r == side - 1 || c == 0 || c == side - 1) && cells.at<double>(r, c) > split) {
        ++light_border;
      }
    }
  }
  if (light_border > kPredictedBorderErrors) return std::nullopt;
  const cv::Mat bits = cells(cv::Rect(1, 1, code_bits_, code_bits_)) > split;
  const int own = Hamming(bits, codes_.at(marker));
  if (own > kPredictedMaxBitErrors) return std::nullopt;
  for (const auto& [other, other_code] : codes_) {
    cv::Mat rotated = other_code.clone();
    for (int rot = 0; rot < 4; ++rot) {
      if ((other != marker || rot != 0) && Hamming(bits, rotated) < own + kPredictedCodeMargin) {
        return std::nullopt;  // as close to another code (or this one turned): not confirmed
      }
      cv::rotate(rotated, rotated, cv::ROTATE_90_CLOCKWISE);
    }
  }
  return MarkerObservation{marker, corners, true};
}

double Tracker::Squareness(const std::vector<cv::Point2f>& corners,
                           std::array<Vec2, 4>* world) const {
  std::vector<cv::Point2d> px(corners.begin(), corners.end());
  const std::vector<cv::Point2d> ideal = geometry_.camera.Undistort(px);
  std::array<Vec2, 4> w;
  for (std::size_t i = 0; i < 4; ++i) w[i] = geometry_.marker_plane.ToWorld(ideal[i]);
  // How square the marker looks at its known size in the world.
  const double side = config_.aruco().marker_size_mm();
  double err2 = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const double e = (w[i] - w[(i + 1) % 4]).norm() - side;
    err2 += e * e / 4.0;
  }
  if (world != nullptr) *world = w;
  return std::clamp(1.0 - std::sqrt(err2) / (0.1 * side), 0.0, 1.0);
}

bool Tracker::LooksSquare(const std::vector<cv::Point2f>& corners, double tolerance) const {
  std::array<Vec2, 4> w;
  (void)Squareness(corners, &w);
  double mean = 0.0;
  std::array<double, 4> sides{};
  for (std::size_t i = 0; i < 4; ++i) {
    sides[i] = (w[i] - w[(i + 1) % 4]).norm();
    mean += sides[i] / 4.0;
  }
  double err2 = 0.0;
  for (double side : sides) err2 += (side - mean) * (side - mean) / 4.0;
  const double diagonals = std::abs((w[0] - w[2]).norm() - (w[1] - w[3]).norm());
  return std::sqrt(err2) <= tolerance * mean && diagonals <= tolerance * std::sqrt(2.0) * mean;
}

void Tracker::UpdateRobot(RobotTrack& track, const MarkerObservation& obs, double t) {
  std::array<Vec2, 4> w;
  const double quality = Squareness(obs.corners, &w);
  const Vec2 centre = (w[0] + w[1] + w[2] + w[3]) / 4.0;
  double px_side = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    px_side += cv::norm(obs.corners[i] - obs.corners[(i + 1) % 4]) / 4.0;
  }
  Update(track.filter, centre, MarkerHeading(w), quality, t);
  track.marker_px = px_side;
  track.corners = obs.corners;
  track.measured_now = true;
  track.code_read_frames = obs.code_read ? track.code_read_frames + 1 : 0;
  if (marker_size_samples_.size() < kMarkerSizeSamples) {
    // Side measured in the image against the side expected there from marker_size_mm.
    const std::vector<cv::Point2f> expected = PredictedCorners(track, t);
    double expected_side = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
      expected_side += cv::norm(expected[i] - expected[(i + 1) % 4]) / 4.0;
    }
    if (expected_side > 0) marker_size_samples_.push_back(px_side / expected_side);
    if (marker_size_samples_.size() == kMarkerSizeSamples) {
      std::vector<double> v = marker_size_samples_;
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      stats_.marker_size_ratio = v[v.size() / 2];
    }
  }
}

std::string Tracker::TakeMarkerSizeWarning() {
  const double r = stats_.marker_size_ratio;
  if (marker_size_warned_ || r == 0.0 || std::abs(r - 1.0) <= 0.1) return "";
  marker_size_warned_ = true;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "markers measure %.0f mm in the image (median of %zu), perception.aruco."
                "marker_size_mm is %.0f mm: positions and the beetle's mask assume the "
                "configured size (set it to what the markers measure?)",
                r * config_.aruco().marker_size_mm(), marker_size_samples_.size(),
                config_.aruco().marker_size_mm());
  return buf;
}

cv::Mat Tracker::RobotMask(const cv::Rect& roi, double t) const {
  cv::Mat mask(roi.size(), CV_8U, cv::Scalar(0));
  const auto& a = config_.aruco();
  const double grow =
      (a.plate_size_mm() + 2.0 * config_.beetle().robot_mask_margin_mm()) / a.marker_size_mm();
  for (const auto& [marker, track] : robots_) {
    if (t - track.filter.last_seen > config_.filter().lost_timeout_s()) continue;
    // The plate: the marker square scaled about its centre, on the marker plane.
    const Pose2 pose{track.filter.PredictAt(t), track.filter.theta};
    const double half = a.marker_size_mm() * grow / 2.0;
    const Vec2 f = UnitVector(pose.theta) * half;
    const Vec2 l = UnitVector(pose.theta + kTwoPi / 4) * half;
    std::vector<cv::Point> poly;
    const std::array<Vec2, 4> cs{pose.position + f + l, pose.position + f - l,
                                 pose.position - f - l, pose.position - f + l};
    for (std::size_t i = 0; i < 4; ++i) {
      for (int k = 0; k < 4; ++k) {  // densified edges: lens distortion bends them
        const Vec2 p = cs[i] + (cs[(i + 1) % 4] - cs[i]) * (k / 4.0);
        const cv::Point2d q = geometry_.MarkerPlaneToPixel(p);
        poly.emplace_back(static_cast<int>(std::lround(q.x)) - roi.x,
                          static_cast<int>(std::lround(q.y)) - roi.y);
      }
    }
    cv::fillConvexPoly(mask, poly, cv::Scalar(255));
  }
  return mask;
}

void Tracker::DetectBeetle(const cv::Mat& gray, double t) {
  const auto& b = config_.beetle();
  const cv::Rect image(0, 0, gray.cols, gray.rows);
  const double timeout = config_.filter().lost_timeout_s();
  const bool tracked = beetle_.filter.initialised && t - beetle_.filter.last_seen <= timeout;
  const double area_px = floor_mm_per_px_ * floor_mm_per_px_;
  const double min_area = b.min_area_mm2() / area_px;
  const double max_area = b.max_area_mm2() / area_px;

  struct Candidate {
    bool ok = false;
    Vec2 centroid;
    double axis = 0.0;
    double proj_min = 0.0, proj_max = 0.0;
    bool touches_mask = false;
    Vec2 mask_side{0, 0};  // world direction from the centroid towards the masked pixels
    double area = 0.0;
  };
  auto search = [&](const cv::Rect& roi, const std::optional<Vec2>& near) {
    Candidate best;
    if (roi.width < 4 || roi.height < 4) return best;
    // Flat field: each pixel against the local floor brightness, a grey closing wider than
    // the insect (on a 4x smaller image, with a margin around the window), so vignetting,
    // shadows and slow light changes cancel; insect pixels are darker than dark_ratio of it
    // (and than dark_threshold).
    const int pad = closing_px_;
    const cv::Rect outer =
        cv::Rect(roi.x - pad, roi.y - pad, roi.width + 2 * pad, roi.height + 2 * pad) & image;
    cv::Mat small;
    cv::resize(gray(outer), small, cv::Size((outer.width + 3) / 4, (outer.height + 3) / 4), 0, 0,
               cv::INTER_AREA);
    const int k = OddAtLeast3(closing_px_ / 4.0 + 1.0);
    cv::morphologyEx(small, small, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
    cv::Mat floor_level_px;
    cv::resize(small, floor_level_px, outer.size(), 0, 0, cv::INTER_LINEAR);
    cv::Mat ratio;
    cv::divide(gray(roi), cv::max(floor_level_px(roi - outer.tl()), 1.0), ratio, 1.0, CV_32F);
    cv::Mat dark = (ratio < b.dark_ratio()) & (gray(roi) < b.dark_threshold());
    const cv::Mat mask = RobotMask(roi, t);
    dark.setTo(0, mask);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
    int chosen = -1;
    double best_score = std::numeric_limits<double>::infinity();
    for (int i = 1; i < n; ++i) {
      const double area = stats.at<int>(i, cv::CC_STAT_AREA);
      // A partly hidden beetle may be smaller than min_area: allow half of it.
      if (area > max_area || area < 0.4 * min_area) continue;
      const cv::Point2d c(centroids.at<double>(i, 0) + roi.x, centroids.at<double>(i, 1) + roi.y);
      double score = -area;
      if (near) {
        score = (geometry_.PixelToFloor(c) - *near).norm();
      } else {
        const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                           stats.at<int>(i, cv::CC_STAT_WIDTH),
                           stats.at<int>(i, cv::CC_STAT_HEIGHT));
        if (!(Elongation(labels(box) == i) >= kMinAcquireElongation)) continue;
      }
      if (score < best_score) {
        best_score = score;
        chosen = i;
      }
    }
    if (chosen < 0) return best;
    const cv::Rect box(
        stats.at<int>(chosen, cv::CC_STAT_LEFT), stats.at<int>(chosen, cv::CC_STAT_TOP),
        stats.at<int>(chosen, cv::CC_STAT_WIDTH), stats.at<int>(chosen, cv::CC_STAT_HEIGHT));
    // Grey-weighted world moments over the blob, grown by one pixel to take in its edge.
    cv::Mat blob = (labels(box) == chosen);
    cv::Mat grown;
    const cv::Rect gbox = cv::Rect(box.x - 2, box.y - 2, box.width + 4, box.height + 4) &
                          cv::Rect(0, 0, roi.width, roi.height);
    cv::Mat blob_g(gbox.size(), CV_8U, cv::Scalar(0));
    blob.copyTo(blob_g(cv::Rect(box.x - gbox.x, box.y - gbox.y, box.width, box.height)));
    cv::dilate(blob_g, grown, cv::Mat(), cv::Point(-1, -1), 1);
    std::vector<cv::Point2d> px;
    std::vector<double> weights;
    const double floor_level = b.dark_ratio() * 1.25;
    for (int v = 0; v < gbox.height; ++v) {
      for (int u = 0; u < gbox.width; ++u) {
        if (grown.at<std::uint8_t>(v, u) == 0) continue;
        const int iu = gbox.x + u;
        const int iv = gbox.y + v;
        if (mask.at<std::uint8_t>(iv, iu) != 0) {
          best.touches_mask = true;
          continue;
        }
        const double g = ratio.at<float>(iv, iu);
        const double w = std::clamp((floor_level - g) / floor_level, 0.0, 1.0);
        if (w <= 0) continue;
        px.emplace_back(iu + roi.x, iv + roi.y);
        weights.push_back(w);
      }
    }
    if (px.size() < 3) return best;
    // Mask pixels next to the blob tell which end is hidden.
    Vec2 mask_sum(0, 0);
    int mask_count = 0;
    if (best.touches_mask) {
      cv::Mat ring;
      cv::dilate(grown, ring, cv::Mat(), cv::Point(-1, -1), 2);
      std::vector<cv::Point2d> mpx;
      for (int v = 0; v < gbox.height; ++v) {
        for (int u = 0; u < gbox.width; ++u) {
          if (ring.at<std::uint8_t>(v, u) != 0 &&
              mask.at<std::uint8_t>(gbox.y + v, gbox.x + u) != 0) {
            mpx.emplace_back(gbox.x + u + roi.x, gbox.y + v + roi.y);
          }
        }
      }
      for (const auto& p : geometry_.camera.Undistort(mpx)) {
        mask_sum += geometry_.floor.ToWorld(p);
        ++mask_count;
      }
    }
    const std::vector<cv::Point2d> ideal = geometry_.camera.Undistort(px);
    std::vector<Vec2> world;
    double sw = 0.0;
    Vec2 m(0, 0);
    for (std::size_t i = 0; i < ideal.size(); ++i) {
      world.push_back(geometry_.floor.ToWorld(ideal[i]));
      m += weights[i] * world.back();
      sw += weights[i];
    }
    m /= sw;
    double sxx = 0, syy = 0, sxy = 0;
    for (std::size_t i = 0; i < world.size(); ++i) {
      const Vec2 d = world[i] - m;
      sxx += weights[i] * d.x() * d.x();
      syy += weights[i] * d.y() * d.y();
      sxy += weights[i] * d.x() * d.y();
    }
    best.ok = true;
    best.centroid = m;
    best.axis = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    best.area = sw;
    const Vec2 axis = UnitVector(best.axis);
    best.proj_min = std::numeric_limits<double>::infinity();
    best.proj_max = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < world.size(); ++i) {
      if (weights[i] < 0.5) continue;
      const double p = (world[i] - m).dot(axis);
      best.proj_min = std::min(best.proj_min, p);
      best.proj_max = std::max(best.proj_max, p);
    }
    if (mask_count > 0) best.mask_side = mask_sum / mask_count - m;
    return best;
  };

  Candidate c;
  if (tracked) {
    const Vec2 predicted = beetle_.filter.PredictAt(t);
    const cv::Point2d centre = geometry_.FloorToPixel(predicted);
    const double r = b.search_radius_mm() / floor_mm_per_px_;
    const cv::Rect roi = cv::Rect(static_cast<int>(centre.x - r), static_cast<int>(centre.y - r),
                                  static_cast<int>(2 * r), static_cast<int>(2 * r)) &
                         image;
    c = search(roi, predicted);
  }
  if (!c.ok) c = search(image, std::nullopt);
  if (!c.ok) {
    ++stats_.beetle_misses;
    return;
  }

  // Head or tail: keep continuity with the current heading; motion decides when fast.
  double heading = c.axis;
  if (beetle_.heading_known) {
    if (std::cos(heading - beetle_.filter.theta) < 0) heading += std::numbers::pi;
  }
  beetle_.history.emplace_back(t, c.centroid);
  while (beetle_.history.size() > 2 && beetle_.history.front().first < t - 0.2) {
    beetle_.history.pop_front();
  }
  const auto& [t0, p0] = beetle_.history.front();
  const Vec2 motion = c.centroid - p0;
  const bool moving = t - t0 > 0.05 && motion.norm() / (t - t0) > b.min_speed_mm_s();
  if (moving) {
    const bool backward = motion.dot(UnitVector(heading)) < 0;
    if (!beetle_.heading_known) {
      if (backward) heading += std::numbers::pi;
      beetle_.heading_known = true;
      beetle_.backward_frames = 0;
    } else if (backward) {
      if (++beetle_.backward_frames >= static_cast<int>(b.flip_frames())) {
        heading += std::numbers::pi;
        beetle_.backward_frames = 0;
      }
    } else {
      beetle_.backward_frames = 0;
    }
  }
  heading = WrapTwoPi(heading);
  const Vec2 axis = UnitVector(heading);
  // Extents along the heading (front = towards the head).
  const bool flipped = std::cos(heading - c.axis) < 0;
  const double front = flipped ? -c.proj_min : c.proj_max;
  const double back = flipped ? -c.proj_max : -c.proj_min;
  Vec2 centre = c.centroid;
  double quality = beetle_.heading_known ? 1.0 : 0.5;
  if (!c.touches_mask) {
    if (beetle_.heading_known) {
      const double k = 1.0 / (1.0 + std::min(beetle_.extent_samples, 50));
      beetle_.extent_front += k * (front - beetle_.extent_front);
      beetle_.extent_back += k * (back - beetle_.extent_back);
      ++beetle_.extent_samples;
    }
  } else {
    quality *= 0.6;
    if (beetle_.extent_samples >= 5) {
      // Place the centre from the tip away from the hiding plate.
      if (c.mask_side.dot(axis) < 0) {
        centre = c.centroid + axis * (front - beetle_.extent_front);
      } else {
        centre = c.centroid - axis * (back - beetle_.extent_back);
      }
    }
  }
  if (!IsFinite(centre) || !std::isfinite(heading) || centre.x() < -kArenaMarginMm ||
      centre.y() < -kArenaMarginMm || centre.x() > arena_mm_.x() + kArenaMarginMm ||
      centre.y() > arena_mm_.y() + kArenaMarginMm) {
    ++stats_.beetle_outside_arena;  // not a beetle: never MEASURED
    ++stats_.beetle_misses;
    return;
  }
  Update(beetle_.filter, centre, heading, quality, t);
}

}  // namespace brids::perception
