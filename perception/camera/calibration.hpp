// Producing the calibration files: intrinsics from chessboard views (cv::calibrateCamera),
// checked view by view, and the camera pose from reference markers at known positions
// (cv::solvePnP), checked marker by marker; the marker-plane / floor maps follow from the pose.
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

// The chessboard corners found in each image.
struct ChessboardView {
  std::string name;
  std::vector<cv::Point2f> corners;  // cols x rows, row by row, subpixel
};
struct ChessboardViews {
  cv::Size image_size;
  std::vector<ChessboardView> views;
  std::vector<std::string> skipped;  // "name: why" for images without a board
};

// Finds the board in 'images' (named by 'names' in messages). Images in which the board is not
// found are skipped and listed; throws CalibrationError for an image of another size than the
// first or an empty image.
ChessboardViews FindChessboards(const std::vector<cv::Mat>& images,
                                const std::vector<std::string>& names, const ChessboardSpec& board);

// When a view is an outlier: its reprojection rms exceeds both 'ratio' x the median view rms
// and 'min_px'. Outliers are dropped one at a time (the worst first) and the rest recalibrated.
struct ViewCheck {
  double ratio = 3.0;
  double min_px = 0.5;
  int min_views = 3;  // fewer left: refused
};

struct ViewResidual {
  std::string name;
  double rms_px = 0.0;  // in the final fit; for a dropped view, in the fit that dropped it
  bool dropped = false;
  double limit_px = 0.0;  // the limit it exceeded (dropped views)
};

struct IntrinsicsFit {
  Intrinsics intrinsics;
  double rms_px = 0.0;  // reprojection error over the views used
  int views_used = 0;
  std::vector<std::string> skipped;  // "name: why" for images that were not used
  std::vector<ViewResidual> views;   // every view with a board, in input order
};

// Calibrates from the views, dropping outlier views per 'check'. Throws CalibrationError
// (naming the dropped views and with advice) when fewer than check.min_views remain.
IntrinsicsFit CalibrateViews(const ChessboardViews& views, const ChessboardSpec& board,
                             const ViewCheck& check = {});

// FindChessboards + CalibrateViews.
IntrinsicsFit CalibrateIntrinsics(const std::vector<cv::Mat>& images,
                                  const std::vector<std::string>& names,
                                  const ChessboardSpec& board, const ViewCheck& check = {});

// A reference marker: its centre at 'world' on the horizontal plane z = height_mm (a marker
// glued to the floor has height 0; one on a post, the post's height).
struct ArenaMarker {
  int id = 0;
  Vec2 world{0, 0};
  double height_mm = 0.0;
};

// Heights above this are refused (as perception.aruco.marker_height_mm).
inline constexpr double kMaxMarkerHeightMm = 1000.0;

// "ID,X_MM,Y_MM[,Z_MM]" (the --marker syntax of brids_calibrate and brids_render); Z defaults to
// 'default_height_mm'. Throws std::invalid_argument ("'spec': ...") for another shape or a
// height outside [0, kMaxMarkerHeightMm].
ArenaMarker ParseArenaMarker(const std::string& spec, double default_height_mm);

struct MarkerResidual {
  int id = 0;
  double reprojection_px = 0.0;  // centre reprojected through the solved pose (ideal pixels)
  double fit_mm = 0.0;           // seen centre on its plane vs the given position
  // Leave-one-out: the position of this marker as the pose solved from the others sees it, vs
  // the given one (NaN with fewer than 4 markers).
  Vec2 predicted{0, 0};
  double loo_mm = 0.0;
  // The marker's side as this fit measures it: its four corners, undistorted and met with its
  // plane through the solved pose, the mean of the four edges. A lens model that is wrong (a
  // distortion coefficient's sign flipped, say) is absorbed by the pose from the centres — the
  // camera moves up or down and the leave-one-out check still agrees — but it scales every
  // marker: against the printed side, that is what shows it.
  double side_mm = 0.0;
};

struct ArenaFit {
  CameraPose pose;
  PlaneMap marker_plane;  // the robots' markers
  PlaneMap floor;
  CameraPlacement placement;  // camera above the floor
  double rms_px = 0.0;        // centre reprojection
  double rms_mm = 0.0;        // fit_mm rms
  double max_loo_mm = 0.0;
  std::vector<MarkerResidual> markers;  // in the order given
};

// Finds the 'markers' in 'image' (of 'dictionary', aruco_compat names), solves the camera pose
// from their centres (cv::solvePnP, markers at any heights), and derives the robots' marker
// plane at 'robot_marker_height_mm' and the floor. Throws CalibrationError naming missing marker
// ids, a wrong image size, fewer than 4 markers, or a camera not above every marker.
ArenaFit FitArena(const cv::Mat& image, const CameraModel& camera,
                  const std::vector<ArenaMarker>& markers, double robot_marker_height_mm,
                  const std::string& dictionary = "DICT_4X4_1000");

// "" when every marker's leave-one-out error is within 'max_loo_mm', else one line naming the
// worst marker, its given and predicted position and the limit.
std::string ArenaFitProblem(const ArenaFit& fit, const std::vector<ArenaMarker>& markers,
                            double max_loo_mm);

// "" when every marker's measured side (MarkerResidual::side_mm) is within 'max_ratio' (e.g.
// 0.015 = 1.5 %) of 'printed_mm', the reference markers' printed side; else one line naming the
// marker furthest off, both sides, the camera height the fit found and what to check (the
// intrinsics' distortion and camera matrix, or the printed side given).
std::string MarkerSizeProblem(const ArenaFit& fit, double printed_mm, double max_ratio);

// The calibration markers of a 'w' x 'h' mm arena: ids 20..27 at the corners and edge
// midpoints, 100 mm inside the walls, on posts of 'height_mm'.
std::vector<ArenaMarker> DefaultArenaMarkers(double w, double h, double height_mm = 50.0);

// Centre of a marker from its observed corners: undistorted, then the intersection of the
// diagonals (exact under perspective).
cv::Point2d IdealMarkerCentre(const CameraModel& camera, const std::vector<cv::Point2f>& corners);

}  // namespace brids::perception
