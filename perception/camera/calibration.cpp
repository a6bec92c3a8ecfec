#include "perception/camera/calibration.hpp"

#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "perception/aruco_compat.hpp"

namespace brids::perception {

IntrinsicsFit CalibrateIntrinsics(const std::vector<cv::Mat>& images,
                                  const std::vector<std::string>& names,
                                  const ChessboardSpec& board) {
  if (board.cols < 2 || board.rows < 2 || !(board.square_mm > 0)) {
    throw CalibrationError("chessboard: needs >= 2x2 inner corners and a positive square size");
  }
  IntrinsicsFit fit;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<cv::Point3f> board_points;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      board_points.emplace_back(static_cast<float>(c * board.square_mm),
                                static_cast<float>(r * board.square_mm), 0.0F);
    }
  }
  cv::Size size;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string name = i < names.size() ? names[i] : "image " + std::to_string(i);
    const cv::Mat& img = images[i];
    if (img.empty()) throw CalibrationError(name + ": empty or unreadable image");
    if (size.area() == 0) size = img.size();
    if (img.size() != size) {
      throw CalibrationError(name + ": image is " + std::to_string(img.cols) + "x" +
                             std::to_string(img.rows) + ", the first was " +
                             std::to_string(size.width) + "x" + std::to_string(size.height));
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
      fit.skipped.push_back(name + ": chessboard " + std::to_string(board.cols) + "x" +
                            std::to_string(board.rows) + " not found");
      continue;
    }
    cv::cornerSubPix(gray, corners, {5, 5}, {-1, -1},
                     {cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-4});
    image_points.push_back(corners);
    object_points.push_back(board_points);
  }
  fit.views_used = static_cast<int>(image_points.size());
  if (fit.views_used < 3) {
    throw CalibrationError("chessboard calibration: only " + std::to_string(fit.views_used) +
                           " usable views, need at least 3");
  }
  cv::Mat k, d;
  std::vector<cv::Mat> rvecs, tvecs;
  fit.rms_px =
      cv::calibrateCamera(object_points, image_points, size, k, d, rvecs, tvecs, cv::CALIB_FIX_K3);
  fit.intrinsics.image_size = size;
  fit.intrinsics.camera_matrix = cv::Matx33d(k);
  for (int i = 0; i < 5; ++i) fit.intrinsics.distortion[i] = d.at<double>(0, i);
  return fit;
}

std::vector<ArenaMarker> DefaultArenaMarkers(double w, double h) {
  const double m = 100.0;
  const std::vector<Vec2> at{{m, m},         {w / 2, m},     {w - m, m}, {w - m, h / 2},
                             {w - m, h - m}, {w / 2, h - m}, {m, h - m}, {m, h / 2}};
  std::vector<ArenaMarker> out;
  for (std::size_t i = 0; i < at.size(); ++i) out.push_back({20 + static_cast<int>(i), at[i]});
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

ArenaFit FitArena(const cv::Mat& image, const CameraModel& camera,
                  const std::vector<ArenaMarker>& markers, double marker_height_mm) {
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
  tuning.subpixel = true;
  tuning.refine_window = 3;
  const aruco::Detector detector(tuning);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  detector.Detect(gray, corners, ids);
  std::map<int, std::size_t> seen;
  for (std::size_t i = 0; i < ids.size(); ++i) seen.emplace(ids[i], i);
  std::vector<cv::Point2d> ideal;
  std::vector<Vec2> world;
  std::string missing;
  for (const ArenaMarker& m : markers) {
    const auto it = seen.find(m.id);
    if (it == seen.end()) {
      missing += (missing.empty() ? "" : ", ") + std::to_string(m.id);
      continue;
    }
    ideal.push_back(IdealMarkerCentre(camera, corners[it->second]));
    world.push_back(m.world);
  }
  if (!missing.empty()) {
    throw CalibrationError("arena image: marker(s) " + missing + " not found (" +
                           std::to_string(ids.size()) + " markers detected)");
  }
  ArenaFit fit{FitPlaneMap(ideal, world, marker_height_mm), PlaneMap(), CameraPlacement()};
  fit.floor = DerivePlaneMap(camera, fit.marker_plane.map, 0.0);
  fit.placement = PlacementAbove(camera, fit.floor);
  return fit;
}

}  // namespace brids::perception
