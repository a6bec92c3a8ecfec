#include "perception/tracker/tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "perception/render/scripted_motion.hpp"
#include "perception/testing/default_scene.hpp"
#include "perception/tracker/annotate.hpp"
#include "perception/tracker/bad_frames.hpp"
#include "perception/tracker/frame_source.hpp"

namespace brids::perception {
namespace {

class TrackerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new config::Config(testing::DefaultConfig());
    renderer_ = new Renderer(testing::DefaultRenderer(*config_));
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete config_;
  }
  // The beetle's entity id (perception.beetle.entity_id, by default the wire's insect id 0).
  static std::uint32_t Beetle() { return config_->perception().beetle().entity_id(); }
  static const TrackedPose* Find(const FrameResult& r, std::uint32_t id) {
    for (const auto& p : r.poses) {
      if (p.entity_id == id) return &p;
    }
    return nullptr;
  }
  static config::Config* config_;
  static Renderer* renderer_;
};
config::Config* TrackerTest::config_ = nullptr;
Renderer* TrackerTest::renderer_ = nullptr;

TEST_F(TrackerTest, TracksAShortClipAccurately) {
  ScriptOptions o;
  o.frames = 40;
  const auto clip = ScriptedClip(o);
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  double se = 0;
  int n = 0;
  for (std::size_t k = 0; k < clip.size(); ++k) {
    const FrameResult r =
        tracker.Track(renderer_->Render(clip[k], k), static_cast<std::int64_t>(k));
    for (const auto& truth : clip[k].robots) {
      const TrackedPose* p = Find(r, truth.marker_id);
      ASSERT_NE(p, nullptr) << "frame " << k << " robot " << truth.marker_id;
      EXPECT_EQ(p->state, TrackState::kMeasured);
      se += (p->pose.position - truth.pose.position).squaredNorm();
      ++n;
      EXPECT_LT(std::abs(WrapPi(p->pose.theta - truth.pose.theta)), 0.05);
    }
    const TrackedPose* b = Find(r, Beetle());
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->kind, EntityKind::kInsect);
    EXPECT_LT((b->pose.position - clip[k].beetle->position).norm(), 4.0) << "frame " << k;
  }
  EXPECT_LT(std::sqrt(se / n), 1.0);
  // After the first frame the windows do the work.
  EXPECT_LE(tracker.stats().full_scans, 2);
  EXPECT_GT(tracker.stats().window_hits, 30 * 10);
}

TEST_F(TrackerTest, UnknownMarkerIsCountedAndNeverReported) {
  WorldState s;
  s.robots.push_back({2, {{600, 600}, 0.0}});
  s.robots.push_back({42, {{1200, 600}, 0.0}});  // not in the default map 1..10
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  const FrameResult r = tracker.Track(renderer_->Render(s, 0), 0);
  EXPECT_NE(Find(r, 2), nullptr);
  EXPECT_EQ(Find(r, 42), nullptr);
  EXPECT_EQ(tracker.stats().unknown_marker_detections, 1);
  EXPECT_EQ(r.unknown_markers, std::vector<int>{42});
}

TEST_F(TrackerTest, BeetleIsNotAcquiredFromTheMarkerOfAnUntrackedRobot) {
  // At 50 mm a marker's dark square has a beetle's area; an unknown marker is never masked.
  const auto c = testing::DefaultConfig(
      {"perception.aruco.marker_size_mm=50", "perception.aruco.plate_size_mm=66"});
  const Renderer renderer = testing::DefaultRenderer(c);
  WorldState s;
  s.robots.push_back({42, {{1500, 500}, 0.3}});
  s.beetle = Pose2{{600, 1200}, 1.0};
  Tracker tracker(c.perception(), renderer.TrueGeometry());
  const FrameResult r = tracker.Track(renderer.Render(s, 0), 0);
  const TrackedPose* b = Find(r, Beetle());
  ASSERT_NE(b, nullptr);
  EXPECT_LT((b->pose.position - s.beetle->position).norm(), 3.0);
  EXPECT_EQ(r.unknown_markers, std::vector<int>{42});
}

// Light the tracker has never seen: over the clip the lamps dim to 40 % and a shadow darkens
// the left of the image by up to another 40 % (applied to the rendered frames from outside the
// renderer). The floor then falls below the old fixed dark_threshold (90) around the beetle.
TEST_F(TrackerTest, BeetleIsFollowedThroughDimmingLightAndAShadow) {
  ScriptOptions o;
  o.frames = 60;
  o.touching = false;
  const auto clip = ScriptedClip(o);
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  int measured = 0;
  double se = 0.0;
  for (std::size_t k = 0; k < clip.size(); ++k) {
    cv::Mat frame;
    renderer_->Render(clip[k], k).convertTo(frame, CV_32F);
    const double dim = 1.0 - 0.6 * static_cast<double>(k) / static_cast<double>(clip.size() - 1);
    for (int u = 0; u < frame.cols; ++u) {
      const double shadow = 1.0 - 0.4 * std::max(0.0, 1.0 - u / (0.6 * frame.cols));
      frame.col(u) *= dim * shadow;
    }
    frame.convertTo(frame, CV_8U);
    const FrameResult r = tracker.Track(frame, static_cast<std::int64_t>(k));
    const TrackedPose* b = Find(r, Beetle());
    if (b == nullptr || b->state != TrackState::kMeasured) continue;
    ++measured;
    const double e = (b->pose.position - clip[k].beetle->position).norm();
    se += e * e;
    EXPECT_LT(e, 5.0) << "frame " << k;
  }
  EXPECT_GE(measured, 59);
  EXPECT_LT(std::sqrt(se / std::max(measured, 1)), 2.0);
  EXPECT_EQ(tracker.stats().beetle_measured, measured);
}

// A dark elongated blob outside the arena (x < 0, still in view) is not a beetle: no MEASURED
// pose, counted as a miss outside the arena.
TEST_F(TrackerTest, BeetleOutsideTheArenaIsNeverMeasured) {
  WorldState s;
  s.robots.push_back({2, {{600, 600}, 0.0}});
  s.beetle = Pose2{{-70, 900}, 1.4};
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  for (std::int64_t k = 0; k < 5; ++k) {
    const FrameResult r = tracker.Track(renderer_->Render(s, static_cast<std::uint64_t>(k)), k);
    for (const auto& p : r.poses) {
      if (p.kind != EntityKind::kInsect) continue;
      EXPECT_NE(p.state, TrackState::kMeasured) << "frame " << k;
    }
  }
  EXPECT_EQ(tracker.stats().beetle_measured, 0);
  EXPECT_EQ(tracker.stats().beetle_misses, 5);
  EXPECT_EQ(tracker.stats().beetle_outside_arena, 5);
}

// Robots 9 and 10 parked in contact (the detector misses them there); then their markers are
// swapped (marker 9 where 10 was and back): a marker confirmed on a predicted quad is only
// ever its own, so no MEASURED pose of either id is at the other's place.
TEST_F(TrackerTest, MarkersInContactAreConfirmedByTheirOwnCodeOnly) {
  ScriptOptions o;
  o.frames = 90;
  o.parked_pairs = 1;
  o.touching = false;
  auto clip = ScriptedClip(o);
  for (std::size_t k = 70; k < clip.size(); ++k) {
    std::swap(clip[k].robots[8].marker_id, clip[k].robots[9].marker_id);
  }
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  int measured_in_contact = 0;
  for (std::size_t k = 0; k < clip.size(); ++k) {
    const FrameResult r =
        tracker.Track(renderer_->Render(clip[k], k), static_cast<std::int64_t>(k));
    for (const auto& truth : clip[k].robots) {
      const TrackedPose* p = Find(r, truth.marker_id);
      if (p == nullptr || p->state != TrackState::kMeasured) continue;
      EXPECT_LT((p->pose.position - truth.pose.position).norm(), 3.0)
          << "frame " << k << " marker " << truth.marker_id;
      if (k >= 50 && k < 70 && truth.marker_id >= 9) ++measured_in_contact;
    }
  }
  EXPECT_EQ(measured_in_contact, 2 * 20);  // parked in contact, before the swap: all found
  EXPECT_GT(tracker.stats().predicted_decodes, 0);
}

// 70 mm markers tracked with marker_size_mm 60: one warning with both sizes, once; none when
// the size is right.
TEST_F(TrackerTest, AWrongMarkerSizeIsWarnedAboutOnceWithBothFigures) {
  ScriptOptions o;
  o.frames = 8;
  const auto clip = ScriptedClip(o);
  const auto wrong = testing::DefaultConfig({"perception.aruco.marker_size_mm=60"});
  Tracker bad(wrong.perception(), renderer_->TrueGeometry());
  Tracker good(config_->perception(), renderer_->TrueGeometry());
  std::vector<std::string> warnings;
  for (std::size_t k = 0; k < clip.size(); ++k) {
    const cv::Mat frame = renderer_->Render(clip[k], k);
    (void)bad.Track(frame, static_cast<std::int64_t>(k));
    (void)good.Track(frame, static_cast<std::int64_t>(k));
    if (std::string w = bad.TakeMarkerSizeWarning(); !w.empty()) warnings.push_back(w);
    EXPECT_EQ(good.TakeMarkerSizeWarning(), "");
  }
  ASSERT_EQ(warnings.size(), 1U);
  const std::string head = "markers measure ";
  ASSERT_EQ(warnings[0].rfind(head, 0), 0U) << warnings[0];
  EXPECT_NEAR(std::stoi(warnings[0].substr(head.size())), 70, 2) << warnings[0];
  EXPECT_NE(warnings[0].find("marker_size_mm is 60 mm"), std::string::npos) << warnings[0];
  EXPECT_NEAR(good.stats().marker_size_ratio, 1.0, 0.03);
}

TEST_F(TrackerTest, MarkerMapFromConfigRenamesRobots) {
  auto c = testing::DefaultConfig({});
  auto* m = c.mutable_perception()->add_markers();
  m->set_marker_id(42);
  m->set_robot_id(3);
  WorldState s;
  s.robots.push_back({42, {{1200, 600}, 0.0}});
  s.robots.push_back({2, {{600, 600}, 0.0}});  // not in the explicit map any more
  Tracker tracker(c.perception(), renderer_->TrueGeometry());
  const FrameResult r = tracker.Track(renderer_->Render(s, 0), 0);
  ASSERT_NE(Find(r, 3), nullptr);
  EXPECT_LT((Find(r, 3)->pose.position - Vec2(1200, 600)).norm(), 2.0);
  EXPECT_EQ(Find(r, 2), nullptr);
  EXPECT_EQ(Find(r, 42), nullptr);
}

TEST_F(TrackerTest, DuplicateMarkerMapIsRejectedNamingTheField) {
  auto c = testing::DefaultConfig({});
  for (int i = 0; i < 2; ++i) {
    auto* m = c.mutable_perception()->add_markers();
    m->set_marker_id(5);
    m->set_robot_id(static_cast<std::uint32_t>(i + 1));
  }
  try {
    Tracker t(c.perception(), renderer_->TrueGeometry());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("perception.markers[1].marker_id"), std::string::npos);
  }
}

TEST_F(TrackerTest, BadFramesAreRejectedBridgedThenLost) {
  WorldState s;
  s.robots.push_back({4, {{800, 700}, 0.5}});
  s.beetle = Pose2{{1400, 900}, 0.0};
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  ASSERT_EQ(Find(tracker.Track(renderer_->Render(s, 0), 0), 4)->state, TrackState::kMeasured);
  const FrameResult empty = tracker.Track(cv::Mat(), 1);
  EXPECT_TRUE(empty.rejected);
  EXPECT_NE(empty.rejection.find("frame 1"), std::string::npos);
  ASSERT_NE(Find(empty, 4), nullptr);
  EXPECT_EQ(Find(empty, 4)->state, TrackState::kPredicted);
  const FrameResult small = tracker.Track(cv::Mat(480, 640, CV_8U, cv::Scalar(0)), 2);
  EXPECT_TRUE(small.rejected);
  EXPECT_NE(small.rejection.find("640x480"), std::string::npos) << small.rejection;
  const FrameResult wrong = tracker.Track(cv::Mat(768, 1024, CV_32F, cv::Scalar(0)), 3);
  EXPECT_TRUE(wrong.rejected);
  EXPECT_EQ(tracker.stats().rejected_frames, 3);
  // Frames without the robot or the beetle: predicted until the timeout, then LOST.
  const cv::Mat nothing = renderer_->Render(WorldState{}, 4);
  const auto timeout = config_->perception().filter().lost_timeout_s();
  const auto fps = config_->perception().source().fps();
  bool lost = false;
  for (std::int64_t k = 4; k < 4 + static_cast<std::int64_t>(fps * timeout) + 3; ++k) {
    const FrameResult r = tracker.Track(nothing, k);
    const TrackedPose* p = Find(r, 4);
    ASSERT_NE(p, nullptr);
    const double age = static_cast<double>(k) / fps;
    if (age > timeout) {
      EXPECT_EQ(p->state, TrackState::kLost) << k;
      EXPECT_TRUE(std::isnan(p->pose.position.x()));
      EXPECT_EQ(p->quality, 0.0);
      EXPECT_EQ(Find(r, Beetle())->state, TrackState::kLost);
      lost = true;
    } else {
      EXPECT_EQ(p->state, TrackState::kPredicted) << k;
      EXPECT_LT(p->quality, 1.0);
    }
  }
  EXPECT_TRUE(lost);
  // Reacquired by the periodic full scan once it is back.
  bool back = false;
  for (std::int64_t k = 100; k < 112 && !back; ++k) {
    const FrameResult r = tracker.Track(renderer_->Render(s, static_cast<std::uint64_t>(k)), k);
    back = Find(r, 4)->state == TrackState::kMeasured;
  }
  EXPECT_TRUE(back);
}

TEST(FrameSource, MissingUnreadableAndBadPatternAreClearErrors) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_sources";
  std::filesystem::create_directories(dir);
  config::CameraSource src;
  src.set_kind(config::CameraSource::VIDEO_FILE);
  try {
    (void)OpenFrameSource(src, (dir / "missing.mkv").string());
    FAIL();
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.mkv: video file does not exist"),
              std::string::npos);
  }
  { std::ofstream(dir / "garbage.mkv") << "this is not a video"; }
  EXPECT_THROW((void)OpenFrameSource(src, (dir / "garbage.mkv").string()), SourceError);
  src.set_kind(config::CameraSource::IMAGE_SEQUENCE);
  EXPECT_THROW((void)OpenFrameSource(src, (dir / "f_%s.png").string()), SourceError);
  EXPECT_THROW((void)OpenFrameSource(src, (dir / "none_%03d.png").string()), SourceError);
  src.set_kind(config::CameraSource::SIMULATED);
  EXPECT_THROW((void)OpenFrameSource(src, ""), SourceError);
  // A V4L2 camera cannot be opened on a test machine; a device that is not there is named.
  src.set_kind(config::CameraSource::V4L2);
  src.set_device_index(63);
  ASSERT_FALSE(std::filesystem::exists("/dev/video63"));
  try {
    (void)OpenFrameSource(src, "");
    FAIL();
  } catch (const SourceError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/dev/video63: no such V4L2 device (perception.source.device_index 63)");
  }
}

TEST_F(TrackerTest, AnnotationDrawsEveryTrackedEntityInItsColour) {
  ScriptOptions o;
  o.frames = 3;
  const auto clip = ScriptedClip(o);
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  FrameResult r;
  for (std::size_t k = 0; k < 3; ++k) {
    r = tracker.Track(renderer_->Render(clip[k], k), static_cast<std::int64_t>(k));
  }
  const cv::Mat frame = renderer_->Render(clip[2], 2);
  const ArenaGeometry& g = tracker.geometry();
  const cv::Mat view = Annotate(frame, r, g, 70, 45);
  ASSERT_EQ(view.type(), CV_8UC3);
  ASSERT_EQ(view.size(), frame.size());
  int robots = 0;
  for (const auto& p : r.poses) {
    ASSERT_EQ(p.state, TrackState::kMeasured) << p.entity_id;
    const bool insect = p.kind == EntityKind::kInsect;
    const cv::Point2d px =
        insect ? g.FloorToPixel(p.pose.position) : g.MarkerPlaneToPixel(p.pose.position);
    const cv::Point at(static_cast<int>(std::lround(px.x)), static_cast<int>(std::lround(px.y)));
    EXPECT_EQ(view.at<cv::Vec3b>(at), insect ? kBeetleColour : kMeasuredColour) << p.entity_id;
    robots += insect ? 0 : 1;
    // The camera frame itself is grey there: the colour is the annotation's.
    const std::uint8_t grey = frame.at<std::uint8_t>(at);
    EXPECT_NE(cv::Vec3b(grey, grey, grey), view.at<cv::Vec3b>(at));
  }
  EXPECT_EQ(robots, 10);
  // A LOST entity is listed, never drawn at a position; a rejected frame gives a black view.
  FrameResult lost;
  lost.rejected = true;
  lost.rejection = "frame 7: empty or corrupt frame";
  lost.poses.push_back({3, EntityKind::kRobot, {{NAN, NAN}, NAN}, 0.0, TrackState::kLost});
  const cv::Mat black = Annotate(cv::Mat(), lost, g, 70, 45);
  ASSERT_EQ(black.size(), frame.size());
  EXPECT_EQ(black.at<cv::Vec3b>(700, 1000), cv::Vec3b(0, 0, 0));
  cv::Mat red;
  cv::inRange(black, cv::Scalar(0, 0, 180), cv::Scalar(80, 80, 255), red);
  EXPECT_GT(cv::countNonZero(red), 20);  // the "LOST: 3" and "REJECTED" labels
}

TEST(FrameSource, CorruptImageInASequenceIsOneBadFrame) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_seq";
  std::filesystem::create_directories(dir);
  cv::imwrite((dir / "f_000.png").string(), cv::Mat(8, 8, CV_8U, cv::Scalar(1)));
  { std::ofstream(dir / "f_001.png") << "corrupt"; }
  cv::imwrite((dir / "f_002.png").string(), cv::Mat(8, 8, CV_8U, cv::Scalar(2)));
  std::filesystem::remove(dir / "f_003.png");
  config::CameraSource src;
  src.set_kind(config::CameraSource::IMAGE_SEQUENCE);
  auto s = OpenFrameSource(src, (dir / "f_%03d.png").string());
  cv::Mat f;
  EXPECT_EQ(s->Read(f), ReadStatus::kFrame);
  EXPECT_EQ(s->Read(f), ReadStatus::kCorrupt);
  EXPECT_TRUE(f.empty());
  EXPECT_EQ(s->Read(f), ReadStatus::kFrame);
  EXPECT_EQ(f.at<std::uint8_t>(0, 0), 2);
  EXPECT_EQ(s->Read(f), ReadStatus::kEnd);
}

// A live camera that stops giving frames (here OpenCV's capture of a 2-frame video, read as a
// live source: past its end every read fails, as an unplugged camera's do) gives bad frames
// "camera read failed", then kFailed after the limit — never kEnd; a video file ends.
TEST(FrameSource, LiveCameraThatStopsGivingFramesFailsAfterTheLimitInsteadOfEnding) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_live";
  std::filesystem::create_directories(dir);
  const std::string video = (dir / "two.avi").string();
  {
    cv::VideoWriter w(video, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                      cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 2; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * i, 0, 0)));
  }
  cv::VideoCapture cap(video, cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened());
  auto live = LiveCaptureSource(std::move(cap), "/dev/video7", std::chrono::milliseconds(20), 3);
  const auto t0 = std::chrono::steady_clock::now();
  cv::Mat f;
  EXPECT_EQ(live->Read(f), ReadStatus::kFrame);
  EXPECT_EQ(live->Read(f), ReadStatus::kFrame);
  for (int failed = 1; failed <= 2; ++failed) {
    EXPECT_EQ(live->Read(f), ReadStatus::kCorrupt);
    EXPECT_TRUE(f.empty());
    EXPECT_EQ(live->Problem().cause, "camera read failed");
    EXPECT_NE(live->Problem().detail.find("/dev/video7: no frame (" + std::to_string(failed)),
              std::string::npos)
        << live->Problem().detail;
  }
  EXPECT_EQ(live->Read(f), ReadStatus::kFailed);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(60))
      << "a failed read waits a frame period before the next";
  EXPECT_EQ(live->Problem().detail,
            "/dev/video7: no frame in 3 failed reads in a row (unplugged, or a driver error?)");

  config::CameraSource src;
  src.set_kind(config::CameraSource::VIDEO_FILE);
  auto file = OpenFrameSource(src, video);
  EXPECT_EQ(file->Read(f), ReadStatus::kFrame);
  EXPECT_EQ(file->Read(f), ReadStatus::kFrame);
  EXPECT_EQ(file->Read(f), ReadStatus::kEnd);
}

// Each kind of unusable image file is a bad frame whose cause and detail name it, and the
// stream goes on; a truncated PNG (a known format whose data ends early) is not "not an image".
TEST(FrameSource, SequenceNamesWhyAnImageIsUnusable) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_seq_bad";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  cv::Mat noise(64, 64, CV_8UC3);
  cv::randu(noise, 0, 255);
  cv::imwrite((dir / "f_000.png").string(), noise);
  { std::ofstream(dir / "f_001.png"); }  // 0 bytes
  { std::ofstream(dir / "f_002.png") << "not a PNG at all"; }
  {
    std::ifstream in(dir / "f_000.png", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir / "f_003.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  cv::imwrite((dir / "f_004.png").string(), noise);
  config::CameraSource src;
  src.set_kind(config::CameraSource::IMAGE_SEQUENCE);
  auto s = OpenFrameSource(src, (dir / "f_%03d.png").string());
  cv::Mat f;
  EXPECT_EQ(s->Read(f), ReadStatus::kFrame);
  const std::vector<std::pair<std::string, std::string>> expected{
      {"empty file", "f_001.png: empty file (0 bytes)"},
      {"not an image", "f_002.png: not an image file OpenCV can read (16 bytes)"},
      {"undecodable image", "f_003.png: image data cannot be decoded (truncated or corrupt)"}};
  for (const auto& [cause, detail] : expected) {
    EXPECT_EQ(s->Read(f), ReadStatus::kCorrupt) << cause;
    EXPECT_TRUE(f.empty()) << cause;
    EXPECT_EQ(s->Problem().cause, cause);
    EXPECT_NE(s->Problem().detail.find(detail), std::string::npos) << s->Problem().detail;
  }
  EXPECT_EQ(s->Read(f), ReadStatus::kFrame);
  EXPECT_EQ(s->Read(f), ReadStatus::kEnd);
}

// What the source could not decode is rejected by the tracker with the source's reason.
TEST_F(TrackerTest, TrackReadRejectsWhatTheSourceCouldNotDecodeWithItsReason) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_track_read";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "f_0.png"); }
  config::CameraSource src;
  src.set_kind(config::CameraSource::IMAGE_SEQUENCE);
  auto s = OpenFrameSource(src, (dir / "f_%d.png").string());
  Tracker tracker(config_->perception(), renderer_->TrueGeometry());
  cv::Mat f;
  const ReadStatus st = s->Read(f);
  ASSERT_EQ(st, ReadStatus::kCorrupt);
  const FrameResult r = TrackRead(tracker, st, f, *s, 7);
  EXPECT_TRUE(r.rejected);
  EXPECT_EQ(r.cause, "empty file");
  EXPECT_NE(r.rejection.find("frame 7: "), std::string::npos) << r.rejection;
  EXPECT_NE(r.rejection.find("f_0.png: empty file (0 bytes)"), std::string::npos);
  EXPECT_EQ(tracker.stats().rejected_frames, 1);
  const FrameResult small = TrackRead(tracker, ReadStatus::kFrame, cv::Mat(48, 64, CV_8U), *s, 8);
  EXPECT_EQ(small.cause, "wrong size");
  const FrameResult deep =
      TrackRead(tracker, ReadStatus::kFrame, cv::Mat(768, 1024, CV_16U), *s, 9);
  EXPECT_EQ(deep.cause, "wrong type");
  EXPECT_NE(deep.rejection.find("is 16-bit with 1 channels"), std::string::npos) << deep.rejection;
}

// A camera gone bad at 50 fps: every rejected frame counted by cause, the first of each cause
// one line, the rest in one summary at most every period, only when there is something new.
TEST(BadFrameLog, FirstOfEachCauseThenPeriodicSummaries) {
  BadFrameLog log(10.0);
  auto bad = [](std::int64_t frame, const std::string& cause) {
    FrameResult r;
    r.frame_index = frame;
    r.rejected = true;
    r.cause = cause;
    r.rejection = "frame " + std::to_string(frame) + ": " + cause + " detail";
    return r;
  };
  const std::string first = log.Rejected(bad(3, "wrong size"), 100.0);
  EXPECT_NE(first.find("frame 3: wrong size detail: rejected, no poses published"),
            std::string::npos)
      << first;
  EXPECT_NE(first.find("[1 rejected frames]"), std::string::npos) << first;
  EXPECT_EQ(log.Summary(100.0), "");  // nothing beyond the line just logged
  for (std::int64_t k = 4; k < 50; ++k) EXPECT_EQ(log.Rejected(bad(k, "wrong size"), 100.5), "");
  EXPECT_NE(log.Rejected(bad(50, "empty file"), 101.0), "");  // a new cause: its own line
  EXPECT_EQ(log.Rejected(bad(51, "empty file"), 101.0), "");
  EXPECT_EQ(log.Summary(110.9), "");  // not 10 s after the last line yet
  const std::string summary = log.Summary(111.0);
  EXPECT_EQ(summary,
            "47 more rejected frames in the last 10.0 s (frames 4-51: empty file 1, wrong size "
            "46), no poses published from them; 49 rejected frames (empty file 2, wrong size 47) "
            "since the start")
      << summary;
  EXPECT_EQ(log.Summary(200.0), "");  // nothing new
  EXPECT_EQ(log.Rejected(bad(60, "wrong size"), 205.0), "");
  EXPECT_NE(log.Summary(205.0).find("1 more rejected frames in the last 94.0 s (frame 60: wrong "
                                    "size 1)"),
            std::string::npos);
  EXPECT_EQ(log.total(), 50);
  EXPECT_EQ(log.by_cause().at("wrong size"), 48);
  EXPECT_EQ(log.Totals(), "50 rejected frames (empty file 2, wrong size 48)");
  EXPECT_EQ(BadFrameLog(1.0).Totals(), "0 rejected frames");
}

}  // namespace
}  // namespace brids::perception
