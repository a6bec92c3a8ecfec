// Camera geometry of the overhead tracker: pinhole intrinsics with OpenCV's
// radial/tangential distortion (k1 k2 p1 p2 k3), undistortion, and plane maps between
// undistorted ("ideal") pixels and world millimetres on a horizontal plane of the arena.
//
// Two planes matter: the marker plane (markers ride ~50 mm above the floor; its homography
// is fitted from arena-corner markers at known world positions) and the floor (the beetle
// walks on it). The floor map is derived from the marker-plane homography and the
// intrinsics: the homography fixes the camera pose, so the camera height is known and the
// floor is the same pose shifted by the marker height.
//
// Files (cv::FileStorage YAML):
//   intrinsics:  image_width, image_height (int), camera_matrix (3x3 double),
//                distortion_coefficients (1x5 double), rms_reprojection_px (double)
//   homography:  marker_height_mm (double), marker_plane_homography (3x3 double, ideal
//                pixel -> world mm), floor_height_mm, floor_homography (3x3 double),
//                fit_rms_mm (double), and (optional) camera_rotation (3x3), camera_translation
//                (3x1): the camera pose solved from the reference markers
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl/core/geometry.hpp"

namespace brids::perception {

// Any unusable calibration input; what() names the file and the node or the input.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Intrinsics {
  cv::Size image_size;
  cv::Matx33d camera_matrix = cv::Matx33d::eye();
  cv::Vec<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3
};

class CameraModel {
 public:
  // Throws CalibrationError if 'intrinsics' is not a usable pinhole camera.
  explicit CameraModel(const Intrinsics& intrinsics);

  [[nodiscard]] const Intrinsics& intrinsics() const { return intrinsics_; }

  // Distorted (observed) pixel -> ideal pixel of the same camera matrix without distortion.
  [[nodiscard]] cv::Point2d Undistort(const cv::Point2d& pixel) const;
  [[nodiscard]] std::vector<cv::Point2d> Undistort(const std::vector<cv::Point2d>& pixels) const;
  // Ideal pixel -> distorted pixel (inverse of Undistort).
  [[nodiscard]] cv::Point2d Distort(const cv::Point2d& ideal) const;
  // Ideal pixel -> normalised camera coordinates (x/z, y/z) and back.
  [[nodiscard]] cv::Point2d Normalize(const cv::Point2d& ideal) const;
  [[nodiscard]] cv::Point2d Denormalize(const cv::Point2d& normalized) const;
  // The undistorted image (same size and camera matrix).
  [[nodiscard]] cv::Mat UndistortImage(const cv::Mat& image) const;

 private:
  Intrinsics intrinsics_;
};

// The horizontal world plane z = 'height_mm' seen through ideal pixels.
class PlaneMap {
 public:
  PlaneMap() = default;
  // 'pixel_to_world' maps homogeneous ideal pixels to homogeneous world mm; it must be
  // invertible (throws CalibrationError).
  PlaneMap(const cv::Matx33d& pixel_to_world, double height_mm);

  [[nodiscard]] Vec2 ToWorld(const cv::Point2d& ideal_pixel) const;
  [[nodiscard]] cv::Point2d ToPixel(const Vec2& world) const;
  [[nodiscard]] const cv::Matx33d& pixel_to_world() const { return to_world_; }
  [[nodiscard]] double height_mm() const { return height_mm_; }

 private:
  cv::Matx33d to_world_ = cv::Matx33d::eye();
  cv::Matx33d to_pixel_ = cv::Matx33d::eye();
  double height_mm_ = 0.0;
};

struct PlaneFit {
  PlaneMap map;
  double rms_mm = 0.0;  // residual of the fitted points, world mm
  double max_mm = 0.0;
};

// Fits the map of the plane z = 'height_mm' from the ideal (undistorted) pixels 'ideal' of
// points at known 'world' positions on that plane. Needs >= 4 points, not collinear; throws
// CalibrationError otherwise.
PlaneFit FitPlaneMap(const std::vector<cv::Point2d>& ideal, const std::vector<Vec2>& world,
                     double height_mm);

// The map of the plane z = 'target_height_mm', from the map of another horizontal plane and
// the camera's intrinsics (the plane map fixes the camera pose). Throws CalibrationError if
// the map is not a view of a plane in front of the camera.
PlaneMap DerivePlaneMap(const CameraModel& camera, const PlaneMap& known, double target_height_mm);

// Height of the camera centre above the plane of 'map', and its nadir (x, y) in world mm.
struct CameraPlacement {
  double height_mm = 0.0;
  Vec2 nadir{0.0, 0.0};
};
CameraPlacement PlacementAbove(const CameraModel& camera, const PlaneMap& map);

// The camera's pose in the arena: camera coordinates = rotation * world + translation (world
// mm, z up from the floor). Every horizontal plane's map follows from it and the intrinsics.
struct CameraPose {
  cv::Matx33d rotation = cv::Matx33d::eye();
  cv::Vec3d translation{0, 0, 0};
  [[nodiscard]] cv::Vec3d Centre() const { return -(rotation.t() * translation); }
};
// The map of the plane z = 'height_mm' seen by 'camera' at 'pose'. Throws CalibrationError if
// the plane is not in front of the camera.
PlaneMap PlaneAt(const CameraModel& camera, const CameraPose& pose, double height_mm);
// The pose fixed by the map of one horizontal plane (as DerivePlaneMap uses it).
CameraPose PoseFromPlaneMap(const CameraModel& camera, const PlaneMap& map);

// Camera + marker plane + floor: observed pixel <-> world, the tracker's whole geometry.
struct ArenaGeometry {
  CameraModel camera;
  PlaneMap marker_plane;
  PlaneMap floor;

  [[nodiscard]] Vec2 PixelToMarkerPlane(const cv::Point2d& pixel) const {
    return marker_plane.ToWorld(camera.Undistort(pixel));
  }
  [[nodiscard]] Vec2 PixelToFloor(const cv::Point2d& pixel) const {
    return floor.ToWorld(camera.Undistort(pixel));
  }
  [[nodiscard]] cv::Point2d MarkerPlaneToPixel(const Vec2& world) const {
    return camera.Distort(marker_plane.ToPixel(world));
  }
  [[nodiscard]] cv::Point2d FloorToPixel(const Vec2& world) const {
    return camera.Distort(floor.ToPixel(world));
  }
};

// Files. Save* throw CalibrationError if the file cannot be written; Load* if it is
// missing, unreadable, lacks a node or has one of the wrong shape or value.
void SaveIntrinsics(const std::filesystem::path& file, const Intrinsics& intrinsics,
                    double rms_reprojection_px);
Intrinsics LoadIntrinsics(const std::filesystem::path& file);
// 'pose' (from the reference markers) is written as camera_rotation / camera_translation when
// given; files without it are read by recovering the pose from the marker-plane map.
void SavePlaneMaps(const std::filesystem::path& file, const PlaneMap& marker_plane,
                   const PlaneMap& floor, double fit_rms_mm,
                   const std::optional<CameraPose>& pose = std::nullopt);
struct PlaneMaps {
  PlaneMap marker_plane;
  PlaneMap floor;
  std::optional<CameraPose> pose;  // absent in files written before the pose was stored
};
PlaneMaps LoadPlaneMaps(const std::filesystem::path& file);
// The geometry as the files have it (marker plane at the file's marker_height_mm).
ArenaGeometry LoadArenaGeometry(const std::filesystem::path& intrinsics_file,
                                const std::filesystem::path& homography_file);
// The tracker's geometry: the robots' marker plane at 'robot_marker_height_mm'
// (perception.aruco.marker_height_mm) and the floor, both from the file's camera pose. Throws
// CalibrationError naming both heights when the file's robot-marker plane lies at another
// height (more than 0.5 mm off): it was calibrated for other robots.
ArenaGeometry LoadArenaGeometry(const std::filesystem::path& intrinsics_file,
                                const std::filesystem::path& homography_file,
                                double robot_marker_height_mm);

}  // namespace brids::perception
