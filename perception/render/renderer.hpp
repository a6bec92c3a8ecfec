// Synthetic overhead-camera frames from a ground-truth world state.
//
// The scene: a textured floor (z = 0), robots as 70 mm cylinders whose top (z = marker
// height) carries a white square plate with a marker of perception.aruco.dictionary (the
// marker's top edge points along the robot's heading), flat reference markers at their own
// heights (WorldState::reference_markers), a dark beetle silhouette on the floor. The camera is a
// pinhole with OpenCV distortion looking straight down at the arena centre; every sample is
// a ray through the distorted pixel, so lens distortion and the parallax of the raised
// markers are exact. Then vignetting, blur (+ optional defocus and motion blur) and Gaussian
// sensor noise. Noise and floor texture come from RandomStreams of the configured seed:
// the same (settings, state, frame index) gives the same image.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "idl/config/perception.pb.h"
#include "perception/camera/camera_model.hpp"
#include "perception/render/world_state.hpp"

namespace brids::perception {

// A camera placed in the world: intrinsics plus the world -> camera transform.
struct PlacedCamera {
  Intrinsics intrinsics;
  cv::Matx33d rotation = cv::Matx33d::eye();  // world -> camera
  cv::Vec3d translation{0, 0, 0};             // world -> camera
  [[nodiscard]] cv::Vec3d Centre() const { return -(rotation.t() * translation); }
};

// The overhead camera of 'settings' above the centre of a 'arena_w' x 'arena_h' mm arena.
PlacedCamera OverheadCamera(const config::Renderer& settings, double arena_w_mm, double arena_h_mm);

// A chessboard pose (board -> camera) for calibration views.
struct BoardPose {
  cv::Matx33d rotation;
  cv::Vec3d translation;
};
// 'count' varied views of a board of 'board_w' x 'board_h' mm spread over the image of a
// camera 'distance_mm' away, tilted up to ~35 degrees; deterministic for 'seed'.
std::vector<BoardPose> CalibrationBoardPoses(int count, double board_w_mm, double board_h_mm,
                                             double distance_mm, std::uint64_t seed);

// The exact plane maps of 'camera' (what a perfect calibration would produce) with markers
// at 'marker_height_mm'.
ArenaGeometry TrueGeometry(const PlacedCamera& camera, double marker_height_mm);

class Renderer {
 public:
  // 'robot' gives the marker/plate size and height. Throws CalibrationError for an unusable
  // camera.
  Renderer(const config::Renderer& settings, const config::ArucoDetector& robot, double arena_w_mm,
           double arena_h_mm);

  // The 8-bit grey frame 'frame_index' of 'state'.
  [[nodiscard]] cv::Mat Render(const WorldState& state, std::uint64_t frame_index) const;

  // A chessboard of 'cols' x 'rows' inner corners, 'square_mm' squares, held at 'pose'
  // (board -> camera; board corners at z = 0, the first inner corner at the origin), over a
  // grey background; same optics and noise as Render.
  [[nodiscard]] cv::Mat RenderChessboard(int cols, int rows, double square_mm,
                                         const cv::Matx33d& board_rotation,
                                         const cv::Vec3d& board_translation,
                                         std::uint64_t frame_index) const;

  [[nodiscard]] const PlacedCamera& camera() const { return camera_; }
  // Ground-truth plane maps (what a perfect calibration would produce).
  [[nodiscard]] ArenaGeometry TrueGeometry() const;
  // Projects world point (x, y, z) to the observed (distorted) pixel.
  [[nodiscard]] cv::Point2d Project(const cv::Vec3d& world) const;

 private:
  struct Ray {
    cv::Vec3d origin;
    cv::Vec3d direction;  // world frame, z < 0 looking down
  };
  [[nodiscard]] Ray RayAt(double u, double v) const;  // observed pixel -> world ray
  [[nodiscard]] cv::Mat Finish(cv::Mat radiance, std::uint64_t frame_index) const;
  [[nodiscard]] double BeetleValue(const Pose2& beetle, const Vec2& floor_point) const;

  config::Renderer settings_;
  config::ArucoDetector robot_;
  PlacedCamera camera_;
  cv::Mat normalized_;  // CV_64FC2: undistorted normalised coords of each pixel centre
  cv::Mat floor_;       // CV_32F: supersampled floor radiance
  cv::Mat gain_;        // CV_32F: vignetting
  double beetle_centroid_offset_ = 0.0;  // silhouette centroid along the axis, mm
};

}  // namespace brids::perception
