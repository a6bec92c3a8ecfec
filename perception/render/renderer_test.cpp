#include "perception/render/renderer.hpp"

#include <gtest/gtest.h>

#include "perception/aruco_compat.hpp"
#include "perception/camera/calibration.hpp"
#include "perception/render/scripted_motion.hpp"
#include "perception/testing/default_scene.hpp"

namespace brids::perception {
namespace {

class RendererTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new config::Config(testing::DefaultConfig());
    renderer_ = new Renderer(testing::DefaultRenderer(*config_));
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete config_;
  }
  static config::Config* config_;
  static Renderer* renderer_;
};
config::Config* RendererTest::config_ = nullptr;
Renderer* RendererTest::renderer_ = nullptr;

WorldState OneRobotAndBeetle() {
  WorldState s;
  s.robots.push_back({7, {{700, 500}, 1.0}});
  s.beetle = Pose2{{1500, 1200}, 2.0};
  return s;
}

TEST_F(RendererTest, SameFrameIndexSameImageOtherIndexOtherNoise) {
  const WorldState s = OneRobotAndBeetle();
  const cv::Mat a = renderer_->Render(s, 3);
  const cv::Mat b = renderer_->Render(s, 3);
  const cv::Mat c = renderer_->Render(s, 4);
  ASSERT_EQ(a.size(), cv::Size(1024, 768));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
  // Noise sigma 4: frame-to-frame difference has sigma ~ 4 * sqrt(2).
  cv::Mat diff;
  cv::subtract(a, c, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  EXPECT_NEAR(sd[0], 4.0 * std::sqrt(2.0), 1.0);
}

TEST_F(RendererTest, MarkerAppearsWhereTheCameraProjectsItWithItsId) {
  const WorldState s = OneRobotAndBeetle();
  const cv::Mat img = renderer_->Render(s, 0);
  aruco::DetectorTuning t;
  t.subpixel = true;
  const aruco::Detector det(t);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  det.Detect(img, corners, ids);
  ASSERT_EQ(ids.size(), 1U);
  EXPECT_EQ(ids[0], 7);
  const CameraModel cam(renderer_->camera().intrinsics);
  const cv::Point2d centre = cam.Distort(IdealMarkerCentre(cam, corners[0]));
  const cv::Point2d expected = renderer_->Project({700, 500, 50});
  EXPECT_LT(cv::norm(centre - expected), 0.3);
  // The marker's top edge points along the heading: corner 0 -> 1 is the robot's right.
  const cv::Point2d right = renderer_->Project({700 + std::sin(1.0), 500 - std::cos(1.0), 50}) -
                            renderer_->Project({700, 500, 50});
  const cv::Point2f edge = corners[0][1] - corners[0][0];
  EXPECT_GT(right.x * edge.x + right.y * edge.y, 0.0);
}

TEST_F(RendererTest, BeetleIsDarkOnALightFloorAtItsProjection) {
  const WorldState s = OneRobotAndBeetle();
  const cv::Mat img = renderer_->Render(s, 0);
  const cv::Point2d b = renderer_->Project({1500, 1200, 0});
  const cv::Point2d away = renderer_->Project({1500, 1300, 0});
  const double beetle = img.at<std::uint8_t>(static_cast<int>(b.y), static_cast<int>(b.x));
  const double floor = img.at<std::uint8_t>(static_cast<int>(away.y), static_cast<int>(away.x));
  EXPECT_LT(beetle, 70);
  EXPECT_GT(floor, 120);
}

TEST(ScriptedClip, SmoothMotionNoOverlapAndATouchingPhase) {
  ScriptOptions o;
  o.frames = 150;
  const auto clip = ScriptedClip(o);
  ASSERT_EQ(clip.size(), 150U);
  bool touched = false;
  for (std::size_t k = 0; k < clip.size(); ++k) {
    ASSERT_EQ(clip[k].robots.size(), 10U);
    ASSERT_TRUE(clip[k].beetle);
    for (std::size_t i = 0; i < clip[k].robots.size(); ++i) {
      for (std::size_t j = i + 1; j < clip[k].robots.size(); ++j) {
        EXPECT_GT((clip[k].robots[i].pose.position - clip[k].robots[j].pose.position).norm(), 130);
      }
      if (k > 0) {
        EXPECT_LT((clip[k].robots[i].pose.position - clip[k - 1].robots[i].pose.position).norm(),
                  3.0);  // 150 mm/s at 50 fps: smooth, about e-puck speed
      }
    }
    const double d = (clip[k].robots[0].pose.position - clip[k].beetle->position).norm();
    touched = touched || d <= o.robot_body_radius_mm + o.beetle_length_mm / 2 + 1e-9;
  }
  EXPECT_TRUE(touched);
}

}  // namespace
}  // namespace brids::perception
