#include "perception/aruco_compat.hpp"

#include <opencv2/aruco.hpp>

namespace brids::perception::aruco {

struct Detector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::DetectorParameters> params;
};

Detector::Detector(const DetectorTuning& tuning) : impl_(std::make_unique<Impl>()) {
  impl_->dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_1000);
  impl_->params = cv::aruco::DetectorParameters::create();
  auto& p = *impl_->params;
  p.adaptiveThreshWinSizeMin = tuning.threshold_window_min;
  p.adaptiveThreshWinSizeMax = tuning.threshold_window_max;
  p.adaptiveThreshWinSizeStep = tuning.threshold_window_step;
  p.minMarkerPerimeterRate = tuning.min_perimeter_rate;
  p.maxMarkerPerimeterRate = tuning.max_perimeter_rate;
  p.cornerRefinementMethod =
      tuning.subpixel ? cv::aruco::CORNER_REFINE_SUBPIX : cv::aruco::CORNER_REFINE_NONE;
  p.cornerRefinementWinSize = tuning.refine_window;
  p.polygonalApproxAccuracyRate = tuning.polygonal_approx_rate;
  p.perspectiveRemovePixelPerCell = tuning.perspective_px_per_cell;
}

Detector::~Detector() = default;

void Detector::Detect(const cv::Mat& image, std::vector<std::vector<cv::Point2f>>& corners,
                      std::vector<int>& ids) const {
  corners.clear();
  ids.clear();
  cv::aruco::detectMarkers(image, impl_->dictionary, corners, ids, impl_->params);
}

cv::Mat DrawMarker(int id, int side_px) {
  cv::Mat out;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_1000), id, side_px,
                        out, 1);
  return out;
}

}  // namespace brids::perception::aruco
