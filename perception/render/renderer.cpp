#include "perception/render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "idl/core/random_stream.hpp"
#include "perception/aruco_compat.hpp"

namespace brids::perception {
namespace {

constexpr float kMarkerBlack = 25.0F;
constexpr float kPlateWhite = 235.0F;
constexpr float kBodyGrey = 150.0F;
constexpr float kBeetleDark = 35.0F;
constexpr float kBoardBackground = 128.0F;

// Beetle silhouette in its own frame (x forward, y left), mm, before centring: abdomen,
// thorax, head. Inside if any ellipse contains the point.
bool InsideBeetleShape(double x, double y, double length, double width) {
  auto in = [&](double cx, double sx, double sy) {
    const double dx = (x - cx) / sx;
    const double dy = y / sy;
    return dx * dx + dy * dy <= 1.0;
  };
  return in(-0.18 * length, 0.32 * length, 0.5 * width) ||
         in(0.2 * length, 0.1 * length, 0.36 * width) ||
         in(0.4 * length, 0.1 * length, 0.27 * width);
}

// Smooth floor texture: value noise on two scales plus faint 100 mm grid lines.
class FloorTexture {
 public:
  explicit FloorTexture(std::uint64_t seed) {
    RandomStream coarse(seed, "render_floor_coarse");
    RandomStream fine(seed, "render_floor_fine");
    for (auto& v : coarse_) v = coarse.Uniform(-12.0, 12.0);
    for (auto& v : fine_) v = fine.Uniform(-5.0, 5.0);
  }
  [[nodiscard]] double At(double x, double y) const {
    double v = 195.0 + Noise(coarse_, x / 40.0, y / 40.0) + Noise(fine_, x / 5.0, y / 5.0);
    const double gx = std::abs(std::remainder(x, 100.0));
    const double gy = std::abs(std::remainder(y, 100.0));
    if (gx < 0.75 || gy < 0.75) v -= 25.0;
    return v;
  }

 private:
  static constexpr int kN = 64;
  static double Noise(const std::array<double, kN * kN>& g, double x, double y) {
    const double fx = std::floor(x);
    const double fy = std::floor(y);
    const int ix = static_cast<int>(fx);
    const int iy = static_cast<int>(fy);
    const double tx = x - fx;
    const double ty = y - fy;
    auto at = [&](int i, int j) { return g[((i % kN + kN) % kN) * kN + (j % kN + kN) % kN]; };
    const double sx = tx * tx * (3 - 2 * tx);
    const double sy = ty * ty * (3 - 2 * ty);
    const double a = at(ix, iy) + sx * (at(ix + 1, iy) - at(ix, iy));
    const double b = at(ix, iy + 1) + sx * (at(ix + 1, iy + 1) - at(ix, iy + 1));
    return a + sy * (b - a);
  }
  std::array<double, kN * kN> coarse_{};
  std::array<double, kN * kN> fine_{};
};

cv::Vec3d Hit(const cv::Vec3d& origin, const cv::Vec3d& dir, double z) {
  return origin + dir * ((z - origin[2]) / dir[2]);
}

// Distance from 'c' to the segment a-b (2-D).
double SegmentDistance(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((c - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - c).norm();
}

}  // namespace

PlacedCamera OverheadCamera(const config::Renderer& s, double arena_w_mm, double arena_h_mm) {
  PlacedCamera cam;
  const double f = s.camera_height_mm() / s.floor_mm_per_px();
  cam.intrinsics.image_size = {static_cast<int>(s.width_px()), static_cast<int>(s.height_px())};
  cam.intrinsics.camera_matrix =
      cv::Matx33d(f, 0, (s.width_px() - 1) / 2.0, 0, f, (s.height_px() - 1) / 2.0, 0, 0, 1);
  cam.intrinsics.distortion = {s.k1(), s.k2(), 0, 0, 0};
  // Camera x = world x, camera y = -world y (image rows go down the arena), z looks down.
  cam.rotation = cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);
  const cv::Vec3d centre(arena_w_mm / 2.0, arena_h_mm / 2.0, s.camera_height_mm());
  cam.translation = -(cam.rotation * centre);
  return cam;
}

std::vector<BoardPose> CalibrationBoardPoses(int count, double board_w_mm, double board_h_mm,
                                             double distance_mm, std::uint64_t seed) {
  RandomStream rng(seed, "calibration_boards");
  std::vector<BoardPose> poses;
  for (int i = 0; i < count; ++i) {
    const cv::Vec3d rvec(rng.Uniform(-0.6, 0.6), rng.Uniform(-0.6, 0.6), rng.Uniform(-0.3, 0.3));
    cv::Mat r;
    cv::Rodrigues(rvec, r);
    const cv::Matx33d rot(r);
    const double z = distance_mm * rng.Uniform(0.8, 1.2);
    // Board centre somewhere in the middle 60 % of the field of view (about 0.45 z wide).
    const cv::Vec3d centre(rng.Uniform(-0.25, 0.25) * z, rng.Uniform(-0.18, 0.18) * z, z);
    const cv::Vec3d t = centre - rot * cv::Vec3d(board_w_mm / 2, board_h_mm / 2, 0);
    poses.push_back({rot, t});
  }
  return poses;
}

Renderer::Renderer(const config::Renderer& settings, const config::ArucoDetector& robot,
                   double arena_w_mm, double arena_h_mm)
    : settings_(settings),
      robot_(robot),
      camera_(OverheadCamera(settings, arena_w_mm, arena_h_mm)) {
  const CameraModel model(camera_.intrinsics);  // validates
  const cv::Size size = camera_.intrinsics.image_size;
  std::vector<cv::Point2d> pixels;
  pixels.reserve(static_cast<std::size_t>(size.area()));
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> norm;
  cv::undistortPoints(pixels, norm, camera_.intrinsics.camera_matrix, camera_.intrinsics.distortion,
                      cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  normalized_ = cv::Mat(norm, true).reshape(2, size.height);

  // Floor radiance, once (the camera does not move). The texture is smooth at pixel scale
  // apart from faint grid lines, so two samples per pixel side are enough.
  const FloorTexture texture(settings_.seed());
  const int ss = std::min(2, static_cast<int>(settings_.supersampling()));
  floor_.create(size, CV_32F);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      double sum = 0.0;
      for (int a = 0; a < ss; ++a) {
        for (int b = 0; b < ss; ++b) {
          const Ray r = RayAt(u + (b + 0.5) / ss - 0.5, v + (a + 0.5) / ss - 0.5);
          const cv::Vec3d p = Hit(r.origin, r.direction, 0.0);
          sum += texture.At(p[0], p[1]);
        }
      }
      floor_.at<float>(v, u) = static_cast<float>(sum / (ss * ss));
    }
  }

  gain_.create(size, CV_32F);
  const double cx = (size.width - 1) / 2.0;
  const double cy = (size.height - 1) / 2.0;
  const double rmax2 = cx * cx + cy * cy;
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      const double r2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / rmax2;
      gain_.at<float>(v, u) = static_cast<float>(1.0 - settings_.vignetting() * r2);
    }
  }

  // Centroid of the beetle silhouette along its axis (it is symmetric across).
  const double len = settings_.beetle_length_mm();
  const double wid = settings_.beetle_width_mm();
  double sum_x = 0.0;
  double count = 0.0;
  for (double x = -len; x <= len; x += 0.1) {
    for (double y = -wid; y <= wid; y += 0.1) {
      if (InsideBeetleShape(x, y, len, wid)) {
        sum_x += x;
        count += 1.0;
      }
    }
  }
  beetle_centroid_offset_ = count > 0 ? sum_x / count : 0.0;
}

Renderer::Ray Renderer::RayAt(double u, double v) const {
  // Bilinear interpolation of the normalised-coordinate map (smooth; exact at centres).
  const int w = normalized_.cols;
  const int h = normalized_.rows;
  const double cu = std::clamp(u, 0.0, w - 1.000001);
  const double cv_ = std::clamp(v, 0.0, h - 1.000001);
  const int iu = static_cast<int>(cu);
  const int iv = static_cast<int>(cv_);
  const double tu = cu - iu;
  const double tv = cv_ - iv;
  const int iu1 = std::min(iu + 1, w - 1);
  const int iv1 = std::min(iv + 1, h - 1);
  const auto& a = normalized_.at<cv::Vec2d>(iv, iu);
  const auto& b = normalized_.at<cv::Vec2d>(iv, iu1);
  const auto& c = normalized_.at<cv::Vec2d>(iv1, iu);
  const auto& d = normalized_.at<cv::Vec2d>(iv1, iu1);
  // Outside the image the map is extrapolated linearly from the border cell.
  const double eu = u - cu;
  const double ev = v - cv_;
  cv::Vec2d n = (1 - tv) * ((1 - tu) * a + tu * b) + tv * ((1 - tu) * c + tu * d);
  n += eu * (b - a) + ev * (c - a);
  const cv::Vec3d dir = camera_.rotation.t() * cv::Vec3d(n[0], n[1], 1.0);
  return {camera_.Centre(), dir};
}

cv::Point2d Renderer::Project(const cv::Vec3d& world) const {
  std::vector<cv::Point3d> in{cv::Point3d(world[0], world[1], world[2])};
  std::vector<cv::Point2d> out;
  cv::Vec3d rvec;
  cv::Rodrigues(cv::Mat(camera_.rotation), rvec);
  cv::projectPoints(in, rvec, camera_.translation, camera_.intrinsics.camera_matrix,
                    camera_.intrinsics.distortion, out);
  return out.front();
}

ArenaGeometry TrueGeometry(const PlacedCamera& camera, double marker_height_mm) {
  const CameraModel model(camera.intrinsics);
  const CameraPose pose{camera.rotation, camera.translation};
  return ArenaGeometry{model, PlaneAt(model, pose, marker_height_mm), PlaneAt(model, pose, 0.0)};
}

ArenaGeometry Renderer::TrueGeometry() const {
  return perception::TrueGeometry(camera_, robot_.marker_height_mm());
}

double Renderer::BeetleValue(const Pose2& beetle, const Vec2& p) const {
  const Vec2 d = p - beetle.position;
  const double c = std::cos(beetle.theta);
  const double s = std::sin(beetle.theta);
  const double x = c * d.x() + s * d.y() + beetle_centroid_offset_;
  const double y = -s * d.x() + c * d.y();
  return InsideBeetleShape(x, y, settings_.beetle_length_mm(), settings_.beetle_width_mm()) ? 1.0
                                                                                            : 0.0;
}

cv::Mat Renderer::Render(const WorldState& state, std::uint64_t frame_index) const {
  cv::Mat radiance = floor_.clone();
  const cv::Size size = radiance.size();
  const int ss = static_cast<int>(settings_.supersampling());
  const double h = robot_.marker_height_mm();
  const double half_plate = robot_.plate_size_mm() / 2.0;
  const double half_marker = robot_.marker_size_mm() / 2.0;
  const double body_r = settings_.body_radius_mm();

  struct Object {
    cv::Rect box;
    const RobotState* robot = nullptr;
    cv::Mat cells;  // marker cells, black border included (robots, reference markers)
    const ReferenceMarkerState* reference = nullptr;
  };
  const std::string dictionary = config::ArucoDetector::Dictionary_Name(robot_.dictionary());
  const int cells = aruco::MarkerBits(dictionary) + 2;
  // The marker's value at (fwd, left) from its centre along its top edge's direction and to its
  // left, inside the black square of half side 'half': row 0 at the top edge, column 0 at the
  // left edge.
  auto cell_value = [cells](const cv::Mat& bits, double fwd, double left, double half) {
    const int row = std::clamp(static_cast<int>((half - fwd) / (2 * half) * cells), 0, cells - 1);
    const int col = std::clamp(static_cast<int>((half - left) / (2 * half) * cells), 0, cells - 1);
    return bits.at<std::uint8_t>(row, col) > 127 ? kPlateWhite : kMarkerBlack;
  };
  std::vector<Object> objects;
  auto box_of = [&](const std::vector<cv::Vec3d>& pts) {
    std::vector<cv::Point2f> px;
    for (const auto& p : pts) {
      const cv::Point2d q = Project(p);
      px.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    }
    cv::Rect r = cv::boundingRect(px);
    r.x -= 3;
    r.y -= 3;
    r.width += 6;
    r.height += 6;
    return r & cv::Rect(0, 0, size.width, size.height);
  };
  for (const RobotState& robot : state.robots) {
    std::vector<cv::Vec3d> pts;
    const double reach = std::max(half_plate * std::sqrt(2.0), body_r);
    for (int k = 0; k < 8; ++k) {
      const double a = k * kTwoPi / 8;
      for (double z : {0.0, h}) {
        pts.emplace_back(robot.pose.position.x() + reach * std::cos(a),
                         robot.pose.position.y() + reach * std::sin(a), z);
      }
    }
    cv::Mat marker = aruco::DrawMarker(static_cast<int>(robot.marker_id), cells, dictionary);
    objects.push_back({box_of(pts), &robot, marker, nullptr});
  }
  for (const ReferenceMarkerState& m : state.reference_markers) {
    std::vector<cv::Vec3d> pts;
    const double reach = 0.75 * m.side_mm * std::sqrt(2.0);
    for (int k = 0; k < 8; ++k) {
      const double a = k * kTwoPi / 8;
      pts.emplace_back(m.centre.x() + reach * std::cos(a), m.centre.y() + reach * std::sin(a),
                       m.height_mm);
    }
    objects.push_back({box_of(pts), nullptr,
                       aruco::DrawMarker(static_cast<int>(m.marker_id), cells, dictionary), &m});
  }
  if (state.beetle) {
    std::vector<cv::Vec3d> pts;
    const double reach = settings_.beetle_length_mm();
    for (int k = 0; k < 8; ++k) {
      const double a = k * kTwoPi / 8;
      pts.emplace_back(state.beetle->position.x() + reach * std::cos(a),
                       state.beetle->position.y() + reach * std::sin(a), 0.0);
    }
    objects.push_back({box_of(pts), nullptr, cv::Mat(), nullptr});
  }

  // Colour of one ray: the nearest surface it meets (plates, bodies, beetle, floor).
  auto sample = [&](const Ray& ray, const std::vector<const Object*>& here, bool& hit) -> double {
    const cv::Vec3d top = Hit(ray.origin, ray.direction, h);
    const cv::Vec3d bottom = Hit(ray.origin, ray.direction, 0.0);
    const Vec2 top2(top[0], top[1]);
    const Vec2 bottom2(bottom[0], bottom[1]);
    for (const Object* o : here) {
      if (o->robot == nullptr) continue;
      const Pose2& pose = o->robot->pose;
      const Vec2 d = top2 - pose.position;
      const double fwd = d.dot(UnitVector(pose.theta));
      const double left = d.dot(UnitVector(pose.theta + kTwoPi / 4));
      if (std::abs(fwd) <= half_plate && std::abs(left) <= half_plate) {
        hit = true;
        if (std::abs(fwd) < half_marker && std::abs(left) < half_marker) {
          return cell_value(o->cells, fwd, left, half_marker);  // top edge at the front
        }
        return kPlateWhite;
      }
    }
    for (const Object* o : here) {
      if (o->reference == nullptr) continue;
      const ReferenceMarkerState& m = *o->reference;
      const cv::Vec3d at = Hit(ray.origin, ray.direction, m.height_mm);
      const Vec2 d = Vec2(at[0], at[1]) - m.centre;
      const double up = m.theta + kTwoPi / 4;  // the top edge faces +y at theta 0
      const double fwd = d.dot(UnitVector(up));
      const double left = d.dot(UnitVector(up + kTwoPi / 4));
      const double half = m.side_mm / 2.0;
      if (std::abs(fwd) <= 1.5 * half && std::abs(left) <= 1.5 * half) {
        hit = true;
        return std::abs(fwd) < half && std::abs(left) < half ? cell_value(o->cells, fwd, left, half)
                                                             : kPlateWhite;
      }
    }
    for (const Object* o : here) {
      if (o->robot == nullptr) continue;
      if (SegmentDistance(top2, bottom2, o->robot->pose.position) <= body_r) {
        hit = true;
        return kBodyGrey;
      }
    }
    if (state.beetle && BeetleValue(*state.beetle, bottom2) > 0) {
      hit = true;
      return kBeetleDark;
    }
    return 0.0;
  };

  cv::Mat done(size, CV_8U, cv::Scalar(0));
  for (const Object& obj : objects) {
    for (int v = obj.box.y; v < obj.box.y + obj.box.height; ++v) {
      for (int u = obj.box.x; u < obj.box.x + obj.box.width; ++u) {
        if (done.at<std::uint8_t>(v, u) != 0) continue;
        done.at<std::uint8_t>(v, u) = 1;
        std::vector<const Object*> here;
        for (const Object& o : objects) {
          if (o.box.contains({u, v})) here.push_back(&o);
        }
        const double floor_value = radiance.at<float>(v, u);
        double sum = 0.0;
        for (int a = 0; a < ss; ++a) {
          for (int b = 0; b < ss; ++b) {
            bool hit = false;
            const double value =
                sample(RayAt(u + (b + 0.5) / ss - 0.5, v + (a + 0.5) / ss - 0.5), here, hit);
            sum += hit ? value : floor_value;
          }
        }
        radiance.at<float>(v, u) = static_cast<float>(sum / (ss * ss));
      }
    }
  }
  return Finish(radiance, frame_index);
}

cv::Mat Renderer::RenderChessboard(int cols, int rows, double square_mm,
                                   const cv::Matx33d& board_rotation,
                                   const cv::Vec3d& board_translation,
                                   std::uint64_t frame_index) const {
  const cv::Size size = camera_.intrinsics.image_size;
  const int ss = static_cast<int>(settings_.supersampling());
  const cv::Vec3d n(board_rotation(0, 2), board_rotation(1, 2), board_rotation(2, 2));
  cv::Mat radiance(size, CV_32F);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      double sum = 0.0;
      for (int a = 0; a < ss; ++a) {
        for (int b = 0; b < ss; ++b) {
          // Ray in camera coordinates from the normalised map.
          const Ray r = RayAt(u + (b + 0.5) / ss - 0.5, v + (a + 0.5) / ss - 0.5);
          const cv::Vec3d d = camera_.rotation * r.direction;
          const double denom = n.dot(d);
          double value = kBoardBackground;
          if (std::abs(denom) > 1e-12) {
            const double s = n.dot(board_translation) / denom;
            const cv::Vec3d local = board_rotation.t() * (s * d - board_translation);
            // Squares span [-1, cols] x [-1, rows] in square units, plus a white border.
            const double bx = local[0] / square_mm;
            const double by = local[1] / square_mm;
            if (s > 0 && bx >= -1.5 && by >= -1.5 && bx <= cols + 0.5 && by <= rows + 0.5) {
              value = kPlateWhite;
              if (bx >= -1 && by >= -1 && bx < cols && by < rows) {
                const int parity = static_cast<int>(std::floor(bx) + std::floor(by)) & 1;
                value = parity != 0 ? kMarkerBlack : kPlateWhite;
              }
            }
          }
          sum += value;
        }
      }
      radiance.at<float>(v, u) = static_cast<float>(sum / (ss * ss));
    }
  }
  return Finish(radiance, frame_index);
}

cv::Mat Renderer::Finish(cv::Mat radiance, std::uint64_t frame_index) const {
  cv::multiply(radiance, gain_, radiance);
  const double sigma = std::hypot(settings_.blur_sigma_px(), settings_.defocus_sigma_px());
  if (sigma > 0) cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), sigma);
  if (settings_.motion_blur_px() >= 1.0) {
    const int len = static_cast<int>(std::lround(settings_.motion_blur_px()));
    cv::Mat kernel(1, len, CV_32F, cv::Scalar(1.0 / len));
    cv::filter2D(radiance, radiance, -1, kernel);
  }
  if (settings_.noise_sigma() > 0) {
    RandomStream stream(settings_.seed(), "render_noise", static_cast<std::uint32_t>(frame_index));
    cv::RNG rng(stream.NextU64());
    cv::Mat noise(radiance.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, settings_.noise_sigma());
    radiance += noise;
  }
  cv::Mat out;
  radiance.convertTo(out, CV_8U);
  return out;
}

}  // namespace brids::perception
