#include "perception/render/renderer.hpp"

#include <gtest/gtest.h>

#include "perception/aruco_compat.hpp"
#include "perception/camera/calibration.hpp"
#include "perception/render/scripted_motion.hpp"
#include "perception/testing/default_scene.hpp"
#include "perception/tracker/tracker.hpp"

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

// perception.aruco.dictionary reaches the renderer and the tracker: each dictionary a lab may
// print renders, and the tracker finds every robot with its id; a detector of the default 4x4
// dictionary finds none of them in the same frames (so the markers really are of the other one).
TEST(Dictionaries, EachRendersAndTracks) {
  for (const std::string name : {"DICT_5X5_1000", "DICT_6X6_1000", "DICT_APRILTAG_36h11"}) {
    const auto c = testing::DefaultConfig({"perception.aruco.dictionary=" + name});
    const Renderer r = testing::DefaultRenderer(c);
    Tracker tracker(c.perception(), r.TrueGeometry());
    ScriptOptions o;
    o.frames = 3;
    o.touching = false;
    const auto clip = ScriptedClip(o);
    const aruco::Detector default_dictionary(aruco::DetectorTuning{});
    for (std::size_t k = 0; k < clip.size(); ++k) {
      const cv::Mat frame = r.Render(clip[k], k);
      const FrameResult result = tracker.Track(frame, static_cast<std::int64_t>(k));
      int measured = 0;
      for (const TrackedPose& p : result.poses) {
        if (p.kind != EntityKind::kRobot || p.state != TrackState::kMeasured) continue;
        ++measured;
        ASSERT_GE(p.entity_id, 1U);
        ASSERT_LE(p.entity_id, 10U);
        const Pose2& truth = clip[k].robots[p.entity_id - 1].pose;
        EXPECT_LT((p.pose.position - truth.position).norm(), 1.5)
            << name << " robot " << p.entity_id;
      }
      EXPECT_EQ(measured, 10) << name << " frame " << k;
      std::vector<std::vector<cv::Point2f>> corners;
      std::vector<int> ids;
      default_dictionary.Detect(frame, corners, ids);
      for (const int id : ids) EXPECT_FALSE(id >= 1 && id <= 10) << name << ": 4x4 found " << id;
    }
  }
}

TEST(Dictionaries, AnUnknownNameIsRefusedWithItsLineAndTheValidNames) {
  try {
    (void)config::ParseConfig("perception {\n  aruco { dictionary: DICT_9X9_1000 }\n}\n",
                              "lab.pbtxt");
    FAIL() << "accepted";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lab.pbtxt:2:"), std::string::npos) << what;
    EXPECT_NE(what.find("DICT_9X9_1000"), std::string::npos) << what;
    for (const auto& valid : aruco::DictionaryNames()) {
      EXPECT_NE(what.find(valid), std::string::npos) << valid << " not listed: " << what;
    }
  }
  try {
    (void)testing::DefaultConfig({"perception.aruco.dictionary=APRILTAG"});
    FAIL() << "accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("DICT_APRILTAG_36h11"), std::string::npos) << e.what();
  }
  // A marker id the dictionary does not have is named when drawn.
  const auto c = testing::DefaultConfig({"perception.aruco.dictionary=DICT_APRILTAG_36h11"});
  const Renderer r = testing::DefaultRenderer(c);
  WorldState s;
  s.robots.push_back({600, {{700, 500}, 0.0}});
  try {
    (void)r.Render(s, 0);
    FAIL() << "rendered marker 600";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("marker id 600 is not in DICT_APRILTAG_36h11 (ids 0..586)"),
        std::string::npos)
        << e.what();
  }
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
