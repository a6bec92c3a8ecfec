#include "perception/camera/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "perception/aruco_compat.hpp"

namespace brids::perception {

ChessboardViews FindChessboards(const std::vector<cv::Mat>& images,
                                const std::vector<std::string>& names,
                                const ChessboardSpec& board) {
  if (board.cols < 2 || board.rows < 2 || !(board.square_mm > 0)) {
    throw CalibrationError("chessboard: needs >= 2x2 inner corners and a positive square size");
  }
  ChessboardViews out;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string name = i < names.size() ? names[i] : "image " + std::to_string(i);
    const cv::Mat& img = images[i];
    if (img.empty()) throw CalibrationError(name + ": empty or unreadable image");
    if (out.image_size.area() == 0) out.image_size = img.size();
    if (img.size() != out.image_size) {
      throw CalibrationError(name + ": image is " + std::to_string(img.cols) + "x" +
                             std::to_string(img.rows) + ", the first was " +
                             std::to_string(out.image_size.width) + "x" +
                             std::to_string(out.image_size.height));
    }
    cv::Mat gray;
    if (img.channels() == 3) {
      cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
    } else {
      gray = img;
    }
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCorners(gray, {board.cols, board.rows}, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      out.skipped.push_back(name + ": chessboard " + std::to_string(board.cols) + "x" +
                            std::to_string(board.rows) + " not found");
      continue;
    }
    cv::cornerSubPix(gray, corners, {5, 5}, {-1, -1},
                     {cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-4});
    out.views.push_back({name, corners});
  }
  return out;
}

namespace {

std::string Px(double v) {
  std::ostringstream s;
  s << std::setprecision(3) << v << " px";
  return s.str();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

IntrinsicsFit CalibrateViews(const ChessboardViews& views, const ChessboardSpec& board,
                             const ViewCheck& check) {
  std::vector<cv::Point3f> board_points;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      board_points.emplace_back(static_cast<float>(c * board.square_mm),
                                static_cast<float>(r * board.square_mm), 0.0F);
    }
  }
  const int min_views = std::max(3, check.min_views);
  IntrinsicsFit fit;
  fit.skipped = views.skipped;
  for (const ChessboardView& v : views.views) fit.views.push_back({v.name, 0.0, false, 0.0});
  std::vector<std::size_t> active(views.views.size());
  for (std::size_t i = 0; i < active.size(); ++i) active[i] = i;
  std::string dropped;
  for (;;) {
    fit.views_used = static_cast<int>(active.size());
    if (fit.views_used < min_views) {
      throw CalibrationError("chessboard calibration: only " + std::to_string(fit.views_used) +
                             " usable views, need at least " + std::to_string(min_views) +
                             (dropped.empty()
                                  ? std::string()
                                  : " (dropped as outliers: " + dropped +
                                        "; retake those views, check --board and --square-mm, or "
                                        "raise --outlier-ratio / --outlier-min-px)"));
    }
    std::vector<std::vector<cv::Point3f>> object_points(active.size(), board_points);
    std::vector<std::vector<cv::Point2f>> image_points;
    for (const std::size_t i : active) image_points.push_back(views.views[i].corners);
    cv::Mat k, d;
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat std_in, std_ex, per_view;
    fit.rms_px = cv::calibrateCamera(object_points, image_points, views.image_size, k, d, rvecs,
                                     tvecs, std_in, std_ex, per_view, cv::CALIB_FIX_K3);
    fit.intrinsics.image_size = views.image_size;
    fit.intrinsics.camera_matrix = cv::Matx33d(k);
    for (int i = 0; i < 5; ++i) fit.intrinsics.distortion[i] = d.at<double>(0, i);
    std::vector<double> rms;
    for (std::size_t j = 0; j < active.size(); ++j) {
      rms.push_back(per_view.at<double>(static_cast<int>(j)));
      fit.views[active[j]].rms_px = rms.back();
    }
    const double limit = std::max(check.ratio * Median(rms), check.min_px);
    const auto worst = std::max_element(rms.begin(), rms.end());
    if (*worst <= limit) break;
    ViewResidual& bad = fit.views[active[static_cast<std::size_t>(worst - rms.begin())]];
    bad.dropped = true;
    bad.limit_px = limit;
    dropped += (dropped.empty() ? "" : ", ") + bad.name + " " + Px(bad.rms_px);
    active.erase(active.begin() + (worst - rms.begin()));
  }
  return fit;
}

IntrinsicsFit CalibrateIntrinsics(const std::vector<cv::Mat>& images,
                                  const std::vector<std::string>& names,
                                  const ChessboardSpec& board, const ViewCheck& check) {
  return CalibrateViews(FindChessboards(images, names, board), board, check);
}

ArenaMarker ParseArenaMarker(const std::string& spec, double default_height_mm) {
  std::stringstream ss(spec);
  ArenaMarker m;
  char c1 = 0;
  char c2 = 0;
  double x = 0;
  double y = 0;
  m.height_mm = default_height_mm;
  const bool ok = static_cast<bool>(ss >> m.id >> c1 >> x >> c2 >> y) && c1 == ',' && c2 == ',';
  char c3 = 0;
  if (!ok || (!ss.eof() && !(ss >> c3 >> m.height_mm && c3 == ',' && ss.eof()))) {
    throw std::invalid_argument("'" + spec + "': expected ID,X_MM,Y_MM[,Z_MM]");
  }
  if (!std::isfinite(x) || !std::isfinite(y) || !(m.height_mm >= 0) ||
      m.height_mm > kMaxMarkerHeightMm) {
    std::ostringstream s;
    s << "'" << spec << "': height " << m.height_mm << " mm is outside [0, " << kMaxMarkerHeightMm
      << "] mm (Z is the marker's height above the floor)";
    throw std::invalid_argument(s.str());
  }
  m.world = {x, y};
  return m;
}

std::vector<ArenaMarker> DefaultArenaMarkers(double w, double h, double height_mm) {
  const double m = 100.0;
  const std::vector<Vec2> at{{m, m},         {w / 2, m},     {w - m, m}, {w - m, h / 2},
                             {w - m, h - m}, {w / 2, h - m}, {m, h - m}, {m, h / 2}};
  std::vector<ArenaMarker> out;
  for (std::size_t i = 0; i < at.size(); ++i) {
    out.push_back({20 + static_cast<int>(i), at[i], height_mm});
  }
  return out;
}

cv::Point2d IdealMarkerCentre(const CameraModel& camera, const std::vector<cv::Point2f>& corners) {
  std::vector<cv::Point2d> px(corners.begin(), corners.end());
  const auto c = camera.Undistort(px);
  // Intersection of c0-c2 and c1-c3 (homogeneous lines).
  const cv::Vec3d l1 = cv::Vec3d(c[0].x, c[0].y, 1).cross(cv::Vec3d(c[2].x, c[2].y, 1));
  const cv::Vec3d l2 = cv::Vec3d(c[1].x, c[1].y, 1).cross(cv::Vec3d(c[3].x, c[3].y, 1));
  const cv::Vec3d p = l1.cross(l2);
  return {p[0] / p[2], p[1] / p[2]};
}

namespace {

CameraPose PoseOf(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  return {cv::Matx33d(r), cv::Vec3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2))};
}

// Where the ray through ideal pixel 'p' meets the plane z = 'z'.
Vec2 OnPlane(const CameraModel& camera, const CameraPose& pose, const cv::Point2d& p, double z) {
  const cv::Point2d n = camera.Normalize(p);
  const cv::Vec3d dir = pose.rotation.t() * cv::Vec3d(n.x, n.y, 1.0);
  const cv::Vec3d c = pose.Centre();
  const cv::Vec3d hit = c + dir * ((z - c[2]) / dir[2]);
  return {hit[0], hit[1]};
}

}  // namespace

ArenaFit FitArena(const cv::Mat& image, const CameraModel& camera,
                  const std::vector<ArenaMarker>& markers, double robot_marker_height_mm,
                  const std::string& dictionary) {
  const cv::Size expected = camera.intrinsics().image_size;
  if (image.empty()) throw CalibrationError("arena image: empty or unreadable");
  if (image.size() != expected) {
    throw CalibrationError("arena image is " + std::to_string(image.cols) + "x" +
                           std::to_string(image.rows) + ", intrinsics are for " +
                           std::to_string(expected.width) + "x" + std::to_string(expected.height));
  }
  if (markers.size() < 4) throw CalibrationError("arena fit: needs at least 4 markers");
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  aruco::DetectorTuning tuning;
  tuning.dictionary = dictionary;
  tuning.subpixel = true;
  tuning.refine_window = 3;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  try {
    const aruco::Detector detector(tuning);
    detector.Detect(gray, corners, ids);
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(std::string("arena image: ") + e.what());
  }
  std::map<int, std::size_t> seen;
  for (std::size_t i = 0; i < ids.size(); ++i) seen.emplace(ids[i], i);
  std::vector<cv::Point2d> ideal;
  std::vector<std::vector<cv::Point2d>> ideal_corners;
  std::vector<cv::Point3d> world;
  std::string missing;
  for (const ArenaMarker& m : markers) {
    const auto it = seen.find(m.id);
    if (it == seen.end()) {
      missing += (missing.empty() ? "" : ", ") + std::to_string(m.id);
      continue;
    }
    ideal.push_back(IdealMarkerCentre(camera, corners[it->second]));
    ideal_corners.push_back(
        camera.Undistort(std::vector<cv::Point2d>(corners[it->second].begin(),
                                                  corners[it->second].end())));
    world.emplace_back(m.world.x(), m.world.y(), m.height_mm);
  }
  if (!missing.empty()) {
    throw CalibrationError("arena image: marker(s) " + missing + " not found (" +
                           std::to_string(ids.size()) + " markers detected, dictionary " +
                           dictionary + ")");
  }
  // Collinear centres fix no pose (FitPlaneMap refuses them, in the image and in the world).
  std::vector<Vec2> xy;
  for (const auto& w : world) xy.emplace_back(w.x, w.y);
  (void)FitPlaneMap(ideal, xy, 0.0);
  const cv::Matx33d k = camera.intrinsics().camera_matrix;
  auto solve = [&](const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& img,
                   cv::Mat& rvec, cv::Mat& tvec, bool guess) {
    if (!guess) cv::solvePnP(obj, img, k, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP);
    cv::solvePnP(obj, img, k, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  };
  cv::Mat rvec, tvec;
  solve(world, ideal, rvec, tvec, false);
  ArenaFit fit;
  fit.pose = PoseOf(rvec, tvec);
  const cv::Vec3d centre = fit.pose.Centre();
  double top = 0.0;
  for (const auto& w : world) top = std::max(top, w.z);
  if (!(centre[2] > top)) {
    throw CalibrationError("arena fit: the solved camera is " + std::to_string(centre[2]) +
                           " mm above the floor, not above the markers (highest " +
                           std::to_string(top) + " mm): check the markers' positions");
  }
  fit.placement = {centre[2], Vec2(centre[0], centre[1])};
  fit.marker_plane = PlaneAt(camera, fit.pose, robot_marker_height_mm);
  fit.floor = PlaneAt(camera, fit.pose, 0.0);
  std::vector<cv::Point2d> reprojected;
  cv::projectPoints(world, rvec, tvec, k, cv::noArray(), reprojected);
  double sum_px = 0.0;
  double sum_mm = 0.0;
  for (std::size_t i = 0; i < world.size(); ++i) {
    MarkerResidual r;
    r.id = markers[i].id;
    r.reprojection_px = cv::norm(reprojected[i] - ideal[i]);
    r.fit_mm = (OnPlane(camera, fit.pose, ideal[i], world[i].z) - markers[i].world).norm();
    double edges = 0.0;
    for (std::size_t c = 0; c < 4; ++c) {
      edges += (OnPlane(camera, fit.pose, ideal_corners[i][c], world[i].z) -
                OnPlane(camera, fit.pose, ideal_corners[i][(c + 1) % 4], world[i].z))
                   .norm();
    }
    r.side_mm = edges / 4.0;
    r.loo_mm = std::numeric_limits<double>::quiet_NaN();
    r.predicted = {r.loo_mm, r.loo_mm};
    sum_px += r.reprojection_px * r.reprojection_px;
    sum_mm += r.fit_mm * r.fit_mm;
    fit.markers.push_back(r);
  }
  const auto n = static_cast<double>(world.size());
  fit.rms_px = std::sqrt(sum_px / n);
  fit.rms_mm = std::sqrt(sum_mm / n);
  if (world.size() >= 4) {
    // Leave one out: the pose from the others (starting at the full solution, so three points
    // pick the right one of their P3P solutions) predicts where the left-out marker lies.
    for (std::size_t i = 0; i < world.size(); ++i) {
      std::vector<cv::Point3d> obj;
      std::vector<cv::Point2d> img;
      for (std::size_t j = 0; j < world.size(); ++j) {
        if (j == i) continue;
        obj.push_back(world[j]);
        img.push_back(ideal[j]);
      }
      cv::Mat rv = rvec.clone();
      cv::Mat tv = tvec.clone();
      solve(obj, img, rv, tv, true);
      MarkerResidual& r = fit.markers[i];
      r.predicted = OnPlane(camera, PoseOf(rv, tv), ideal[i], world[i].z);
      r.loo_mm = (r.predicted - markers[i].world).norm();
      fit.max_loo_mm = std::max(fit.max_loo_mm, r.loo_mm);
    }
  }
  return fit;
}

std::string MarkerSizeProblem(const ArenaFit& fit, double printed_mm, double max_ratio) {
  const MarkerResidual* worst = nullptr;
  for (const MarkerResidual& r : fit.markers) {
    if (worst == nullptr ||
        std::abs(r.side_mm - printed_mm) > std::abs(worst->side_mm - printed_mm)) {
      worst = &r;
    }
  }
  if (worst == nullptr || std::abs(worst->side_mm / printed_mm - 1.0) <= max_ratio) return "";
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << "reference marker " << worst->id << " measures "
    << worst->side_mm << " mm per side through this fit, printed " << printed_mm << " mm ("
    << std::showpos << 100.0 * (worst->side_mm / printed_mm - 1.0) << std::noshowpos
    << " %, limit " << 100.0 * max_ratio << " %; the camera comes out "
    << fit.placement.height_mm
    << " mm above the floor): the lens model does not fit these markers — check the intrinsics' "
       "distortion coefficients (a sign flipped?) and camera matrix, or the printed side given "
       "(--reference-marker-mm)";
  return s.str();
}

std::string ArenaFitProblem(const ArenaFit& fit, const std::vector<ArenaMarker>& markers,
                            double max_loo_mm) {
  if (!(fit.max_loo_mm > max_loo_mm)) return "";
  std::size_t worst = 0;
  for (std::size_t i = 0; i < fit.markers.size(); ++i) {
    if (fit.markers[i].loo_mm > fit.markers[worst].loo_mm) worst = i;
  }
  const MarkerResidual& r = fit.markers[worst];
  const ArenaMarker& m = markers[worst];
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << "reference marker " << r.id << " given at ("
    << m.world.x() << ", " << m.world.y() << ", " << m.height_mm
    << ") mm: the other markers put it at (" << r.predicted.x() << ", " << r.predicted.y() << "), "
    << r.loo_mm << " mm off (limit --max-loo-mm " << max_loo_mm << "): "
    << (fit.markers.size() <= 4
            ? "a marker's position or height is wrong (with 4 markers one wrong marker moves every "
              "prediction alike: check them all)"
            : "its position or height is the likeliest to be wrong");
  return s.str();
}

}  // namespace brids::perception
