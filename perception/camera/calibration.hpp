// Producing the calibration files: intrinsics from chessboard views (cv::calibrateCamera),
// and the marker-plane / floor maps from one image of arena markers at known positions.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "perception/camera/camera_model.hpp"

namespace brids::perception {

struct ChessboardSpec {
  int cols = 9;             // inner corners per row
  int rows = 6;             // inner corners per column
  double square_mm = 30.0;  // side of one square
};

struct IntrinsicsFit {
  Intrinsics intrinsics;
  double rms_px = 0.0;  // reprojection error
  int views_used = 0;
  std::vector<std::string> skipped;  // "name: why" for images that were not used
};

// Calibrates from 'images' (named by 'names' in messages). Images in which the board is not
// found are skipped and listed; throws CalibrationError for an image of another size than
// the first, an empty image, or fewer than 3 usable views.
IntrinsicsFit CalibrateIntrinsics(const std::vector<cv::Mat>& images,
                                  const std::vector<std::string>& names,
                                  const ChessboardSpec& board);

struct ArenaMarker {
  int id = 0;
  Vec2 world{0, 0};  // marker centre, mm, on the marker plane
};

struct ArenaFit {
  PlaneFit marker_plane;
  PlaneMap floor;
  CameraPlacement placement;  // camera above the floor
};

// Finds the 'markers' in 'image' (4x4 ArUco), fits the marker-plane map at 'marker_height_mm'
// and derives the floor (z = 0). Throws CalibrationError naming missing marker ids, a wrong
// image size, or fewer than 4 markers.
ArenaFit FitArena(const cv::Mat& image, const CameraModel& camera,
                  const std::vector<ArenaMarker>& markers, double marker_height_mm);

// The calibration markers of a 'w' x 'h' mm arena: ids 20..27 at the corners and edge
// midpoints, 100 mm inside the walls, on posts at marker height.
std::vector<ArenaMarker> DefaultArenaMarkers(double w, double h);

// Centre of a marker from its observed corners: undistorted, then the intersection of the
// diagonals (exact under perspective).
cv::Point2d IdealMarkerCentre(const CameraModel& camera, const std::vector<cv::Point2f>& corners);

}  // namespace brids::perception
