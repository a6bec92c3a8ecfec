#include "perception/camera/camera_model.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace brids::perception {
namespace {

const cv::TermCriteria kUndistortCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50,
                                          1e-12);

bool AllFinite(const cv::Matx33d& m) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(m.val[i])) return false;
  }
  return true;
}

cv::Matx33d Normalized(const cv::Matx33d& h) {
  return std::abs(h(2, 2)) > 1e-300 ? h * (1.0 / h(2, 2)) : h;
}

}  // namespace

CameraModel::CameraModel(const Intrinsics& intrinsics) : intrinsics_(intrinsics) {
  const auto& k = intrinsics.camera_matrix;
  if (intrinsics.image_size.width <= 0 || intrinsics.image_size.height <= 0) {
    throw CalibrationError("camera intrinsics: image size must be positive");
  }
  if (!AllFinite(k) || !(k(0, 0) > 0) || !(k(1, 1) > 0) || k(2, 2) != 1.0 || k(1, 0) != 0.0 ||
      k(2, 0) != 0.0 || k(2, 1) != 0.0) {
    throw CalibrationError(
        "camera intrinsics: camera_matrix must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  for (int i = 0; i < 5; ++i) {
    if (!std::isfinite(intrinsics.distortion[i])) {
      throw CalibrationError("camera intrinsics: distortion coefficients must be finite");
    }
  }
}

cv::Point2d CameraModel::Undistort(const cv::Point2d& pixel) const {
  return Undistort(std::vector<cv::Point2d>{pixel}).front();
}

std::vector<cv::Point2d> CameraModel::Undistort(const std::vector<cv::Point2d>& pixels) const {
  std::vector<cv::Point2d> out;
  if (pixels.empty()) return out;
  cv::undistortPoints(pixels, out, intrinsics_.camera_matrix, intrinsics_.distortion, cv::noArray(),
                      intrinsics_.camera_matrix, kUndistortCriteria);
  return out;
}

cv::Point2d CameraModel::Distort(const cv::Point2d& ideal) const {
  const cv::Point2d n = Normalize(ideal);
  const auto& d = intrinsics_.distortion;
  const double r2 = n.x * n.x + n.y * n.y;
  const double radial = 1.0 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = n.x * radial + 2.0 * d[2] * n.x * n.y + d[3] * (r2 + 2.0 * n.x * n.x);
  const double yd = n.y * radial + d[2] * (r2 + 2.0 * n.y * n.y) + 2.0 * d[3] * n.x * n.y;
  return Denormalize({xd, yd});
}

cv::Point2d CameraModel::Normalize(const cv::Point2d& ideal) const {
  const auto& k = intrinsics_.camera_matrix;
  const double y = (ideal.y - k(1, 2)) / k(1, 1);
  const double x = (ideal.x - k(0, 2) - k(0, 1) * y) / k(0, 0);
  return {x, y};
}

cv::Point2d CameraModel::Denormalize(const cv::Point2d& n) const {
  const auto& k = intrinsics_.camera_matrix;
  return {k(0, 0) * n.x + k(0, 1) * n.y + k(0, 2), k(1, 1) * n.y + k(1, 2)};
}

cv::Mat CameraModel::UndistortImage(const cv::Mat& image) const {
  cv::Mat out;
  cv::undistort(image, out, intrinsics_.camera_matrix, intrinsics_.distortion);
  return out;
}

PlaneMap::PlaneMap(const cv::Matx33d& pixel_to_world, double height_mm)
    : to_world_(Normalized(pixel_to_world)), height_mm_(height_mm) {
  const double det = cv::determinant(to_world_);
  if (!AllFinite(to_world_) || !std::isfinite(det) || std::abs(det) < 1e-15) {
    throw CalibrationError("plane map: homography is singular or not finite");
  }
  to_pixel_ = Normalized(to_world_.inv());
}

Vec2 PlaneMap::ToWorld(const cv::Point2d& p) const {
  const cv::Vec3d w = to_world_ * cv::Vec3d(p.x, p.y, 1.0);
  return {w[0] / w[2], w[1] / w[2]};
}

cv::Point2d PlaneMap::ToPixel(const Vec2& world) const {
  const cv::Vec3d p = to_pixel_ * cv::Vec3d(world.x(), world.y(), 1.0);
  return {p[0] / p[2], p[1] / p[2]};
}

PlaneFit FitPlaneMap(const std::vector<cv::Point2d>& ideal, const std::vector<Vec2>& world,
                     double height_mm) {
  if (ideal.size() != world.size()) {
    throw CalibrationError("plane fit: " + std::to_string(ideal.size()) + " pixels but " +
                           std::to_string(world.size()) + " world points");
  }
  if (ideal.size() < 4) {
    throw CalibrationError("plane fit: needs at least 4 points, got " +
                           std::to_string(ideal.size()));
  }
  std::vector<cv::Point2d> w;
  for (const Vec2& v : world) w.emplace_back(v.x(), v.y());
  // Degenerate layouts (all points on a line) fix no homography.
  for (const std::vector<cv::Point2d>* pts :
       {&ideal, static_cast<const std::vector<cv::Point2d>*>(&w)}) {
    cv::Mat m(static_cast<int>(pts->size()), 2, CV_64F);
    for (std::size_t i = 0; i < pts->size(); ++i) {
      m.at<double>(static_cast<int>(i), 0) = (*pts)[i].x;
      m.at<double>(static_cast<int>(i), 1) = (*pts)[i].y;
    }
    cv::Mat cov, mean;
    cv::calcCovarMatrix(m, cov, mean, cv::COVAR_NORMAL | cv::COVAR_ROWS);
    cv::Mat eig;
    cv::eigen(cov, eig);
    if (!(eig.at<double>(1) > 1e-6 * eig.at<double>(0))) {
      throw CalibrationError("plane fit: points are collinear");
    }
  }
  const cv::Mat h = cv::findHomography(ideal, w, 0);
  if (h.empty()) throw CalibrationError("plane fit: points are degenerate (collinear?)");
  PlaneFit fit{PlaneMap(cv::Matx33d(h), height_mm), 0.0, 0.0};
  double sum = 0.0;
  for (std::size_t i = 0; i < ideal.size(); ++i) {
    const double e = (fit.map.ToWorld(ideal[i]) - world[i]).norm();
    sum += e * e;
    fit.max_mm = std::max(fit.max_mm, e);
  }
  fit.rms_mm = std::sqrt(sum / static_cast<double>(ideal.size()));
  return fit;
}

namespace {

// Camera pose relative to the plane of 'map': normalised coords ~ [r1 r2 t] [x y 1]^T.
struct PlanePose {
  cv::Matx33d rotation;  // columns r1 r2 r3, r3 pointing from the plane towards the camera
  cv::Vec3d translation;
};

PlanePose PoseFromMap(const CameraModel& camera, const PlaneMap& map) {
  const cv::Matx33d& k = camera.intrinsics().camera_matrix;
  const cv::Matx33d g = k.inv() * map.pixel_to_world().inv();
  cv::Vec3d g1(g(0, 0), g(1, 0), g(2, 0));
  cv::Vec3d g2(g(0, 1), g(1, 1), g(2, 1));
  cv::Vec3d g3(g(0, 2), g(1, 2), g(2, 2));
  double lambda = 2.0 / (cv::norm(g1) + cv::norm(g2));
  if (!std::isfinite(lambda)) throw CalibrationError("plane map: not a view of a plane");
  if (g3[2] * lambda < 0) lambda = -lambda;  // the plane lies in front of the camera
  cv::Vec3d r1 = g1 * lambda;
  cv::Vec3d r2 = g2 * lambda;
  const cv::Vec3d t = g3 * lambda;
  if (!(t[2] > 0)) throw CalibrationError("plane map: plane is not in front of the camera");
  // Nearest orthonormal pair.
  cv::Matx33d m(r1[0], r2[0], 0, r1[1], r2[1], 0, r1[2], r2[2], 0);
  cv::Vec3d r3 = r1.cross(r2);
  m(0, 2) = r3[0];
  m(1, 2) = r3[1];
  m(2, 2) = r3[2];
  cv::SVD svd(cv::Mat(m), cv::SVD::FULL_UV);
  cv::Mat rm = svd.u * svd.vt;
  cv::Matx33d r(rm);
  r1 = {r(0, 0), r(1, 0), r(2, 0)};
  r2 = {r(0, 1), r(1, 1), r(2, 1)};
  r3 = r1.cross(r2);
  // Camera centre C = -R^T t has C.z = -r3.t; orient r3 so the camera is above the plane.
  if (r3.dot(t) > 0) r3 = -r3;
  return {cv::Matx33d(r1[0], r2[0], r3[0], r1[1], r2[1], r3[1], r1[2], r2[2], r3[2]), t};
}

}  // namespace

PlaneMap PlaneAt(const CameraModel& camera, const CameraPose& pose, double height_mm) {
  // Ideal pixel ~ K [r1 r2 (t + z r3)] [x y 1]^T.
  const cv::Matx33d& r = pose.rotation;
  const cv::Vec3d t = pose.translation + height_mm * cv::Vec3d(r(0, 2), r(1, 2), r(2, 2));
  if (!(t[2] > 0)) throw CalibrationError("plane map: plane is not in front of the camera");
  const cv::Matx33d g(r(0, 0), r(0, 1), t[0], r(1, 0), r(1, 1), t[1], r(2, 0), r(2, 1), t[2]);
  return PlaneMap((camera.intrinsics().camera_matrix * g).inv(), height_mm);
}

CameraPose PoseFromPlaneMap(const CameraModel& camera, const PlaneMap& map) {
  const PlanePose plane = PoseFromMap(camera, map);
  // Plane coordinates (x, y, z - h): world translation = t - h r3.
  const cv::Vec3d r3(plane.rotation(0, 2), plane.rotation(1, 2), plane.rotation(2, 2));
  return {plane.rotation, plane.translation - map.height_mm() * r3};
}

PlaneMap DerivePlaneMap(const CameraModel& camera, const PlaneMap& known, double target_height_mm) {
  return PlaneAt(camera, PoseFromPlaneMap(camera, known), target_height_mm);
}

CameraPlacement PlacementAbove(const CameraModel& camera, const PlaneMap& map) {
  const PlanePose pose = PoseFromMap(camera, map);
  const cv::Vec3d c = -(pose.rotation.t() * pose.translation);
  return {c[2], Vec2(c[0], c[1])};
}

// ---- files ----

namespace {

cv::FileStorage OpenForRead(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) {
    throw CalibrationError(file.string() + ": calibration file does not exist");
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(file.string(), cv::FileStorage::READ)) {
      throw CalibrationError(file.string() + ": cannot open as an OpenCV YAML/XML file");
    }
  } catch (const cv::Exception& e) {
    throw CalibrationError(file.string() + ": not a readable calibration file (" + e.msg + ")");
  }
  return fs;
}

cv::Mat ReadMatrix(const cv::FileStorage& fs, const std::filesystem::path& file,
                   const std::string& node, int rows, int cols) {
  const cv::FileNode n = fs[node];
  if (n.empty()) throw CalibrationError(file.string() + ": missing node '" + node + "'");
  cv::Mat m;
  try {
    n >> m;
  } catch (const cv::Exception& e) {
    throw CalibrationError(file.string() + ": node '" + node + "' is not a matrix");
  }
  if (m.empty() || m.channels() != 1) {
    throw CalibrationError(file.string() + ": node '" + node + "' is not a matrix");
  }
  const bool shape_ok =
      (m.rows == rows && m.cols == cols) ||
      (rows == 1 && m.total() == static_cast<std::size_t>(cols) && (m.rows == 1 || m.cols == 1));
  if (!shape_ok) {
    throw CalibrationError(file.string() + ": node '" + node + "' must be " + std::to_string(rows) +
                           "x" + std::to_string(cols) + ", got " + std::to_string(m.rows) + "x" +
                           std::to_string(m.cols));
  }
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return d.reshape(1, rows);
}

double ReadReal(const cv::FileStorage& fs, const std::filesystem::path& file,
                const std::string& node) {
  const cv::FileNode n = fs[node];
  if (n.empty() || !(n.isReal() || n.isInt())) {
    throw CalibrationError(file.string() + ": missing or non-numeric node '" + node + "'");
  }
  return static_cast<double>(n);
}

template <typename Fn>
void Rethrow(const std::filesystem::path& file, Fn fn) {
  try {
    fn();
  } catch (const CalibrationError& e) {
    throw CalibrationError(file.string() + ": " + e.what());
  }
}

void WriteCheck(cv::FileStorage& fs, const std::filesystem::path& file) {
  if (!fs.isOpened()) throw CalibrationError(file.string() + ": cannot write calibration file");
}

}  // namespace

void SaveIntrinsics(const std::filesystem::path& file, const Intrinsics& in, double rms_px) {
  cv::FileStorage fs(file.string(), cv::FileStorage::WRITE);
  WriteCheck(fs, file);
  fs << "image_width" << in.image_size.width << "image_height" << in.image_size.height;
  fs << "camera_matrix" << cv::Mat(in.camera_matrix);
  fs << "distortion_coefficients" << cv::Mat(in.distortion).reshape(1, 1);
  fs << "rms_reprojection_px" << rms_px;
}

Intrinsics LoadIntrinsics(const std::filesystem::path& file) {
  cv::FileStorage fs = OpenForRead(file);
  Intrinsics in;
  in.image_size = {static_cast<int>(ReadReal(fs, file, "image_width")),
                   static_cast<int>(ReadReal(fs, file, "image_height"))};
  in.camera_matrix = cv::Matx33d(ReadMatrix(fs, file, "camera_matrix", 3, 3));
  const cv::Mat d = ReadMatrix(fs, file, "distortion_coefficients", 1, 5);
  for (int i = 0; i < 5; ++i) in.distortion[i] = d.at<double>(0, i);
  Rethrow(file, [&] { CameraModel check(in); });
  return in;
}

void SavePlaneMaps(const std::filesystem::path& file, const PlaneMap& marker_plane,
                   const PlaneMap& floor, double fit_rms_mm,
                   const std::optional<CameraPose>& pose) {
  cv::FileStorage fs(file.string(), cv::FileStorage::WRITE);
  WriteCheck(fs, file);
  fs << "marker_height_mm" << marker_plane.height_mm();
  fs << "marker_plane_homography" << cv::Mat(marker_plane.pixel_to_world());
  fs << "floor_height_mm" << floor.height_mm();
  fs << "floor_homography" << cv::Mat(floor.pixel_to_world());
  fs << "fit_rms_mm" << fit_rms_mm;
  if (pose) {
    fs << "camera_rotation" << cv::Mat(pose->rotation);
    fs << "camera_translation" << cv::Mat(pose->translation);
  }
}

PlaneMaps LoadPlaneMaps(const std::filesystem::path& file) {
  cv::FileStorage fs = OpenForRead(file);
  const double hm = ReadReal(fs, file, "marker_height_mm");
  const double hf = ReadReal(fs, file, "floor_height_mm");
  const cv::Matx33d m(ReadMatrix(fs, file, "marker_plane_homography", 3, 3));
  const cv::Matx33d f(ReadMatrix(fs, file, "floor_homography", 3, 3));
  PlaneMaps maps;
  Rethrow(file, [&] {
    maps.marker_plane = PlaneMap(m, hm);
    maps.floor = PlaneMap(f, hf);
  });
  if (!fs["camera_rotation"].empty() || !fs["camera_translation"].empty()) {
    CameraPose pose;
    pose.rotation = cv::Matx33d(ReadMatrix(fs, file, "camera_rotation", 3, 3));
    const cv::Mat t = ReadMatrix(fs, file, "camera_translation", 3, 1);
    pose.translation = {t.at<double>(0), t.at<double>(1), t.at<double>(2)};
    for (int i = 0; i < 9; ++i) {
      if (!std::isfinite(pose.rotation.val[i])) {
        throw CalibrationError(file.string() + ": node 'camera_rotation' is not finite");
      }
    }
    const cv::Matx33d orthogonality = pose.rotation.t() * pose.rotation - cv::Matx33d::eye();
    if (cv::norm(orthogonality) > 1e-6) {
      throw CalibrationError(file.string() + ": node 'camera_rotation' is not a rotation");
    }
    maps.pose = pose;
  }
  return maps;
}

ArenaGeometry LoadArenaGeometry(const std::filesystem::path& intrinsics_file,
                                const std::filesystem::path& homography_file) {
  const Intrinsics in = LoadIntrinsics(intrinsics_file);
  const PlaneMaps maps = LoadPlaneMaps(homography_file);
  return ArenaGeometry{CameraModel(in), maps.marker_plane, maps.floor};
}

ArenaGeometry LoadArenaGeometry(const std::filesystem::path& intrinsics_file,
                                const std::filesystem::path& homography_file,
                                double robot_marker_height_mm) {
  const CameraModel camera(LoadIntrinsics(intrinsics_file));
  const PlaneMaps maps = LoadPlaneMaps(homography_file);
  const double file_mm = maps.marker_plane.height_mm();
  if (std::abs(file_mm - robot_marker_height_mm) > 0.5) {
    std::ostringstream msg;
    msg << homography_file.string() << ": its robot-marker plane is at " << file_mm
        << " mm (marker_height_mm; brids_calibrate homography takes it from "
           "perception.aruco.marker_height_mm), but perception.aruco.marker_height_mm is "
        << robot_marker_height_mm
        << " mm: calibrate again with the robots' height, or set perception.aruco.marker_height_mm="
        << file_mm;
    throw CalibrationError(msg.str());
  }
  ArenaGeometry g{camera, maps.marker_plane, maps.floor};
  Rethrow(homography_file, [&] {
    const CameraPose pose = maps.pose ? *maps.pose : PoseFromPlaneMap(camera, maps.marker_plane);
    g.marker_plane = PlaneAt(camera, pose, robot_marker_height_mm);
    g.floor = PlaneAt(camera, pose, 0.0);
  });
  return g;
}

}  // namespace brids::perception
