// MarkerModel: a marker drawn by this test (OpenCV's warpPerspective of its cells, blurred, not
// the project's renderer) is found from a start 2-3 px off, to 0.15 px (a half-pixel slip of
// the model's edges would be 0.4 px); a marker whose black border touches a neighbour's is
// found by the model of its inside only.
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

// Two markers printed to their plates' edges, parked so that their black borders touch along
// a side (no white between: issue 16's robots in contact, as tests/equipment/clip_render.py
// renders them). Drawn here with OpenCV's warp, the neighbour sharing marker 7's right edge.
cv::Mat DrawTouching(const std::vector<cv::Point2f>& quad) {
  cv::Mat image(120, 160, CV_8U, cv::Scalar(170));
  const int px = 40;
  const auto a = -0.5F;
  const auto b = static_cast<float>(6 * px) - 0.5F;
  const std::vector<cv::Point2f> square{{a, a}, {b, a}, {b, b}, {a, b}};
  const cv::Point2f right = quad[1] - quad[0];
  std::vector<cv::Point2f> neighbour;
  for (const auto& c : quad) neighbour.push_back(c + right);
  for (const auto& [id, corners] : {std::pair{7, quad}, std::pair{12, neighbour}}) {
    cv::Mat big;
    cv::resize(aruco::DrawMarker(id, 6, "DICT_4X4_1000"), big, cv::Size(6 * px, 6 * px), 0, 0,
               cv::INTER_NEAREST);
    big = big * (230.0 / 255.0) + (255 - big) * (30.0 / 255.0);
    cv::warpPerspective(big, image, cv::getPerspectiveTransform(square, corners), image.size(),
                        cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  return image;
}

TEST(MarkerModel, TheInsideModelAlignsAMarkerWhoseBorderTouchesANeighbours) {
  const cv::Mat image = DrawTouching(kQuad);
  std::vector<cv::Point2f> start = kQuad;
  for (auto& c : start) c += cv::Point2f(0.8F, -0.6F);  // a prediction a pixel off
  const MarkerModel cells = ModelOf(7);
  // The plate's model expects white where the neighbour's border is: that edge runs away.
  const auto plate = cells.Align(image, start, 30);
  ASSERT_TRUE(plate.has_value());
  double plate_worst = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    plate_worst = std::max(plate_worst, cv::norm(plate->corners[i] - kQuad[i]));
  }
  EXPECT_GT(plate_worst, 2.0) << "the plate model is not pulled by the touching neighbour";
  const MarkerModel inside(aruco::DrawMarker(7, 6, "DICT_4X4_1000") > 127, 6, 3,
                           MarkerModel::Surround::kUnknown);
  const auto a = inside.Align(image, start, 30);
  ASSERT_TRUE(a.has_value());
  EXPECT_GT(a->correlation, 0.9);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(cv::norm(a->corners[i] - kQuad[i]), 0.3) << "corner " << i;
  }
  // Alone on its plate, the inside model finds it as well.
  const Scene alone = Draw(7, kQuad, 230.0);
  const auto b = inside.Align(alone.image, start, 30);
  ASSERT_TRUE(b.has_value());
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(cv::norm(b->corners[i] - kQuad[i]), 0.3) << "alone, corner " << i;
  }
}

TEST(MarkerModel, AQuadLeavingTheImageIsNotAligned) {
  const Scene s = Draw(7, kQuad, 230.0);
  std::vector<cv::Point2f> out = kQuad;
  for (auto& c : out) c.x += 70.0F;  // past the right edge
  EXPECT_FALSE(ModelOf(7).Align(s.image, out, 30).has_value());
}

}  // namespace
}  // namespace brids::perception
