// The one place that knows which cv::aruco API this OpenCV has. OpenCV 4.6 (contrib) uses
// getPredefinedDictionary / DetectorParameters::create() / detectMarkers / drawMarker;
// 4.7+ renamed them (ArucoDetector, generateImageMarker). Everything else in BRIDS calls
// these wrappers only.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

namespace brids::perception::aruco {

// Detector tuning; the defaults are OpenCV's (slow) defaults.
struct DetectorTuning {
  int threshold_window_min = 3;  // adaptive threshold window sizes (odd, px)
  int threshold_window_max = 23;
  int threshold_window_step = 10;
  double min_perimeter_rate = 0.03;  // marker perimeter / max(image side)
  double max_perimeter_rate = 4.0;
  bool subpixel = false;  // CORNER_REFINE_SUBPIX
  int refine_window = 5;
  double polygonal_approx_rate = 0.03;  // contour polygon tolerance / perimeter
  int perspective_px_per_cell = 4;      // resolution of a bit cell when reading the code
};

// A detector bound to the 4x4 dictionary (DICT_4X4_1000, so ids 0..999).
class Detector {
 public:
  explicit Detector(const DetectorTuning& tuning);
  ~Detector();
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  // Detects markers in the 8-bit grey 'image'. 'corners[i]' are marker 'ids[i]''s four
  // corners, clockwise from the marker's own top-left, in 'image' pixels.
  void Detect(const cv::Mat& image, std::vector<std::vector<cv::Point2f>>& corners,
              std::vector<int>& ids) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The 8-bit image of marker 'id' (4x4 dictionary), 'side_px' square, black border included.
cv::Mat DrawMarker(int id, int side_px);

}  // namespace brids::perception::aruco
