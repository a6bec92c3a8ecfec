#include "perception/aruco_compat.hpp"

#include <opencv2/aruco.hpp>
#include <stdexcept>
#include <utility>

namespace brids::perception::aruco {
namespace {

struct Known {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
};

#define BRIDS_DICT(n) \
  Known { #n, cv::aruco::n }
const Known kKnown[] = {
    BRIDS_DICT(DICT_4X4_50),         BRIDS_DICT(DICT_4X4_100),
    BRIDS_DICT(DICT_4X4_250),        BRIDS_DICT(DICT_4X4_1000),
    BRIDS_DICT(DICT_5X5_50),         BRIDS_DICT(DICT_5X5_100),
    BRIDS_DICT(DICT_5X5_250),        BRIDS_DICT(DICT_5X5_1000),
    BRIDS_DICT(DICT_6X6_50),         BRIDS_DICT(DICT_6X6_100),
    BRIDS_DICT(DICT_6X6_250),        BRIDS_DICT(DICT_6X6_1000),
    BRIDS_DICT(DICT_7X7_50),         BRIDS_DICT(DICT_7X7_100),
    BRIDS_DICT(DICT_7X7_250),        BRIDS_DICT(DICT_7X7_1000),
    BRIDS_DICT(DICT_ARUCO_ORIGINAL), BRIDS_DICT(DICT_APRILTAG_16h5),
    BRIDS_DICT(DICT_APRILTAG_25h9),  BRIDS_DICT(DICT_APRILTAG_36h10),
    BRIDS_DICT(DICT_APRILTAG_36h11),
};
#undef BRIDS_DICT

cv::Ptr<cv::aruco::Dictionary> Find(const std::string& name) {
  for (const Known& k : kKnown) {
    if (name == k.name) return cv::aruco::getPredefinedDictionary(k.id);
  }
  std::string valid;
  for (const Known& k : kKnown) valid += std::string(valid.empty() ? "" : ", ") + k.name;
  throw std::invalid_argument("unknown ArUco dictionary '" + name + "' (valid: " + valid + ")");
}

}  // namespace

const std::vector<std::string>& DictionaryNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Known& k : kKnown) out.emplace_back(k.name);
    return out;
  }();
  return names;
}

int MarkerBits(const std::string& dictionary) { return Find(dictionary)->markerSize; }

int MarkerCount(const std::string& dictionary) { return Find(dictionary)->bytesList.rows; }

struct Detector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::DetectorParameters> params;
};

Detector::Detector(const DetectorTuning& tuning) : impl_(std::make_unique<Impl>()) {
  impl_->dictionary = Find(tuning.dictionary);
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

cv::Mat DrawMarker(int id, int side_px, const std::string& dictionary) {
  const cv::Ptr<cv::aruco::Dictionary> dict = Find(dictionary);
  if (id < 0 || id >= dict->bytesList.rows) {
    throw std::invalid_argument("marker id " + std::to_string(id) + " is not in " + dictionary +
                                " (ids 0.." + std::to_string(dict->bytesList.rows - 1) + ")");
  }
  cv::Mat out;
  cv::aruco::drawMarker(dict, id, side_px, out, 1);
  return out;
}

}  // namespace brids::perception::aruco
