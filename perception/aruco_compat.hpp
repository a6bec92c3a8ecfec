// The one place that knows which cv::aruco API this OpenCV has. OpenCV 4.6 (contrib) uses
// getPredefinedDictionary / DetectorParameters::create() / detectMarkers / drawMarker;
// 4.7+ renamed them (ArucoDetector, generateImageMarker). Everything else in BRIDS calls
// these wrappers only.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace brids::perception::aruco {

// The marker dictionaries of OpenCV 4.6, by OpenCV's name without the namespace:
// "DICT_4X4_1000" (BRIDS's default), "DICT_5X5_1000", "DICT_6X6_250", "DICT_APRILTAG_36h11", ...
// (the names of perception.aruco.dictionary).
const std::vector<std::string>& DictionaryNames();
// Code bits per marker side (4 for DICT_4X4_*, 6 for DICT_APRILTAG_36h11, ...) and the number of
// ids (ids are 0..count-1). Throw std::invalid_argument naming the valid names for an unknown one.
int MarkerBits(const std::string& dictionary);
int MarkerCount(const std::string& dictionary);

// Detector tuning; the defaults are OpenCV's (slow) defaults.
struct DetectorTuning {
  std::string dictionary = "DICT_4X4_1000";  // one of DictionaryNames()
  int threshold_window_min = 3;              // adaptive threshold window sizes (odd, px)
  int threshold_window_max = 23;
  int threshold_window_step = 10;
  double min_perimeter_rate = 0.03;  // marker perimeter / max(image side)
  double max_perimeter_rate = 4.0;
  bool subpixel = false;  // CORNER_REFINE_SUBPIX
  int refine_window = 5;
  double polygonal_approx_rate = 0.03;  // contour polygon tolerance / perimeter
  int perspective_px_per_cell = 4;      // resolution of a bit cell when reading the code
};

// A detector bound to 'tuning.dictionary'.
class Detector {
 public:
  // Throws std::invalid_argument for an unknown dictionary.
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

// The 8-bit image of marker 'id' of 'dictionary', 'side_px' square, a black border of one cell
// included (side_px = MarkerBits + 2 gives one pixel per cell). Throws std::invalid_argument for
// an unknown dictionary or an id outside it.
cv::Mat DrawMarker(int id, int side_px, const std::string& dictionary = "DICT_4X4_1000");

}  // namespace brids::perception::aruco
