// MarkerModel: a marker drawn by this test (OpenCV's warpPerspective of its cells, blurred, not
// the project's renderer) is found from a start 2-3 px off, to 0.15 px (a half-pixel slip of
// the model's edges would be 0.4 px).
#include "perception/tracker/marker_align.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "perception/aruco_compat.hpp"

namespace brids::perception {
namespace {

struct Scene {
  cv::Mat image;
  std::vector<cv::Point2f> corners;  // the marker's true corners
};

// Marker 'id' of DICT_4X4_1000 on a light plate, its black square on the quad 'corners', on a
// mid-grey floor, blurred (sigma 1 px) with the plate's brightness 'plate'.
Scene Draw(int id, const std::vector<cv::Point2f>& corners, double plate) {
  const cv::Mat cells = aruco::DrawMarker(id, 6, "DICT_4X4_1000");
  const int px = 40;  // source pixels a cell
  cv::Mat source(8 * px, 8 * px, CV_8U, cv::Scalar(plate));
  cv::Mat big;
  cv::resize(cells, big, cv::Size(6 * px, 6 * px), 0, 0, cv::INTER_NEAREST);
  big = big * (plate / 255.0) + (255 - big) * (30.0 / 255.0);
  big.copyTo(source(cv::Rect(px, px, 6 * px, 6 * px)));
  const auto a = static_cast<float>(px) - 0.5F;  // pixel centres at integer coordinates
  const auto b = static_cast<float>(7 * px) - 0.5F;
  const std::vector<cv::Point2f> square{{a, a}, {b, a}, {b, b}, {a, b}};
  Scene s;
  s.image = cv::Mat(120, 140, CV_8U, cv::Scalar(120));
  cv::warpPerspective(source, s.image, cv::getPerspectiveTransform(square, corners), s.image.size(),
                      cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  cv::GaussianBlur(s.image, s.image, cv::Size(0, 0), 1.0);
  s.corners = corners;
  return s;
}

MarkerModel ModelOf(int id) {
  return MarkerModel(aruco::DrawMarker(id, 6, "DICT_4X4_1000") > 127, 6, 3);
}

const std::vector<cv::Point2f> kQuad{
    {52.3F, 40.7F}, {83.1F, 43.2F}, {80.6F, 74.4F}, {49.5F, 71.2F}};

TEST(MarkerModel, FindsTheMarkerFromAStartAFewPixelsOff) {
  for (double plate : {230.0, 140.0}) {  // a lit plate and one in a dark corner
    const Scene s = Draw(7, kQuad, plate);
    std::vector<cv::Point2f> start = kQuad;
    const std::vector<cv::Point2f> off{{2.5F, -1.5F}, {2.0F, -2.0F}, {1.0F, -1.0F}, {3.0F, 0.5F}};
    for (std::size_t i = 0; i < 4; ++i) start[i] += off[i];
    const auto a = ModelOf(7).Align(s.image, start, 30);
    ASSERT_TRUE(a.has_value());
    EXPECT_GT(a->correlation, 0.95) << plate;
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_LT(cv::norm(a->corners[i] - s.corners[i]), 0.15) << plate << " corner " << i;
    }
  }
}

TEST(MarkerModel, AnotherMarkersModelCorrelatesWorse) {
  const Scene s = Draw(7, kQuad, 230.0);
  const auto own = ModelOf(7).Align(s.image, kQuad, 30);
  const auto other = ModelOf(12).Align(s.image, kQuad, 30);
  ASSERT_TRUE(own.has_value());
  ASSERT_TRUE(other.has_value());
  EXPECT_LT(other->correlation, own->correlation - 0.1);
}

TEST(MarkerModel, AQuadLeavingTheImageIsNotAligned) {
  const Scene s = Draw(7, kQuad, 230.0);
  std::vector<cv::Point2f> out = kQuad;
  for (auto& c : out) c.x += 70.0F;  // past the right edge
  EXPECT_FALSE(ModelOf(7).Align(s.image, out, 30).has_value());
}

}  // namespace
}  // namespace brids::perception
