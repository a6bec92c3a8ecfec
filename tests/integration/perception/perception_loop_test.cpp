// Perception in the loop and the live viewer over real processes: brids_launch runs the main
// job with the tracker (deploy/config/sim_tracker.pbtxt, 1 episode x 60 iterations, 3 agents),
// a headless brids_viewer draws it, and this process watches the bus as an independent DDS
// participant with deep histories. Domain id 170.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <tuple>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"
#include "perception/node/arena_view.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::perception {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using lockstep::NodeArgv;
using lockstep::Process;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_tracker.pbtxt";
constexpr std::uint32_t kIterations = 60;
constexpr std::uint32_t kAgents = 3;
constexpr double kScale = 0.4;  // viewer px per mm

using Key = std::tuple<std::int32_t, std::uint32_t, std::uint32_t>;  // entity, episode, frame

dds::QosOptions Deep() {
  dds::QosOptions o;
  o.history_depth = 100000;
  return o;
}

// One run shared by the tests of this file.
struct LoopRun {
  fs::path dir;
  config::LoadedConfig cfg;
  std::map<Key, wire::Pose> poses;
  std::map<Key, wire::Pose> truth;
  std::vector<wire::Frame> frames;
  std::optional<wire::EpisodeRecord> record;
  int launch_exit = -1;
  int viewer_exit = -1;
  std::string launch_log;
  std::string viewer_log;
  double seconds = 0;
};

LoopRun* g_run = nullptr;

class PerceptionLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto* run = new LoopRun;
    g_run = run;
    run->dir = lockstep::TestDir("perception_loop");
    const std::vector<std::string> overrides{"runtime.domain_id=170", "episode.episodes=1",
                                             "episode.iterations=" + std::to_string(kIterations),
                                             "run.out_dir=" + (run->dir / "out").string()};
    run->cfg = config::LoadConfig(kConfig, overrides);
    dds::Domain domain(170, dds::CycloneXml(run->cfg.config.runtime().network()));
    dds::Participant participant(domain, "perception-loop-test");
    dds::Reader<wire::Pose> poses(participant, dds::kPoseTopic, Deep());
    dds::Reader<wire::Pose> truth(participant, dds::kTruthTopic, Deep());
    dds::Reader<wire::Frame> frames(participant, dds::kFrameTopic, Deep());
    dds::Reader<wire::EpisodeRecord> records(participant, dds::kEpisodeRecordTopic, Deep());

    const auto start = dds::Clock::now();
    Process viewer(
        NodeArgv("brids_viewer", kConfig, overrides,
                 {"--headless", "--snapshots", (run->dir / "shots").string(), "--video",
                  (run->dir / "view.avi").string(), "--max-fps", "30", "--scale", "0.4"}),
        run->dir / "viewer.log", run->dir);
    ASSERT_TRUE(viewer.WaitForLog("viewer ready", dds::In(20s))) << viewer.Log();
    Process launch(NodeArgv("brids_launch", kConfig, overrides), run->dir / "launch.log", run->dir);
    const auto deadline = dds::In(120s);
    while (!run->record && dds::Clock::now() < deadline) {
      poses.WaitForData(dds::In(100ms));
      for (auto& s : poses.Take()) {
        if (s.info.valid) run->poses[{s.data.entity_id, s.data.episode, s.data.frame}] = s.data;
      }
      for (auto& s : truth.Take()) {
        if (s.info.valid) run->truth[{s.data.entity_id, s.data.episode, s.data.frame}] = s.data;
      }
      for (auto& s : frames.Take()) {
        if (s.info.valid) run->frames.push_back(s.data);
      }
      for (auto& s : records.Take()) {
        if (s.info.valid && s.data.episode == 1) run->record = s.data;
      }
    }
    run->launch_exit = lockstep::ExitCode(launch.Wait(dds::In(30s)));
    run->seconds = std::chrono::duration<double>(dds::Clock::now() - start).count();
    run->viewer_exit = viewer.Stop(dds::In(10s));
    run->launch_log = launch.Log();
    run->viewer_log = viewer.Log();
    std::printf("perception in the loop, 3 agents, 1 x %u: %.2f s\n", kIterations, run->seconds);
  }
  static void TearDownTestSuite() {
    delete g_run;
    g_run = nullptr;
  }
};

TEST_F(PerceptionLoop, EpisodeCompletesOnTrackerPoses) {
  const LoopRun& r = *g_run;
  ASSERT_TRUE(r.record) << r.launch_log;
  EXPECT_EQ(r.launch_exit, 0) << r.launch_log;
  EXPECT_EQ(r.record->iterations, kIterations);
  // Only the tracker writes brids/pose: every sample says TRACKER.
  ASSERT_FALSE(r.poses.empty());
  for (const auto& [key, p] : r.poses) {
    ASSERT_EQ(p.source, wire::PoseSource::kTracker) << "entity " << p.entity_id;
  }
  // The final frame came from the tracker with the outcome the coordinator recorded.
  ASSERT_FALSE(r.frames.empty());
  const wire::Frame& last = r.frames.back();
  EXPECT_EQ(last.number, kIterations);
  EXPECT_TRUE(last.truncated || last.terminated);
  EXPECT_DOUBLE_EQ(last.mean_insect_goal_distance_mm, r.record->mean_insect_goal_distance_mm);
  // Agents acted on every frame: the simulator stepped through all of them (truth of frame 60).
  EXPECT_TRUE(r.truth.contains({wire::kInsectEntityId, 1, kIterations}));
}

TEST_F(PerceptionLoop, TrackedPositionsAgreeWithTruth) {
  const LoopRun& r = *g_run;
  std::size_t matched = 0;
  double robot_sq = 0, insect_sq = 0;
  std::size_t robots = 0, insects = 0;
  for (const auto& [key, t] : r.truth) {
    const auto it = r.poses.find(key);
    if (it == r.poses.end()) continue;
    ++matched;
    const double e = std::hypot(it->second.x_mm - t.x_mm, it->second.y_mm - t.y_mm);
    if (t.entity_id == wire::kInsectEntityId) {
      EXPECT_LT(e, 5.0) << "insect, frame " << t.frame;
      insect_sq += e * e;
      ++insects;
    } else {
      EXPECT_LT(e, 3.0) << "robot " << t.entity_id << ", frame " << t.frame << " at (" << t.x_mm
                        << ", " << t.y_mm << "), quality " << it->second.quality;
      robot_sq += e * e;
      ++robots;
    }
  }
  // Most frames are seen on both topics by this observer (keep-last 1 per instance upstream).
  const std::size_t all = (kIterations + 1) * (kAgents + 1);
  EXPECT_GE(matched, all * 9 / 10) << matched << " of " << all;
  ASSERT_GT(robots, 0u);
  ASSERT_GT(insects, 0u);
  std::printf("tracked vs truth: robots %.2f mm rms (%zu), insect %.2f mm rms (%zu)\n",
              std::sqrt(robot_sq / static_cast<double>(robots)), robots,
              std::sqrt(insect_sq / static_cast<double>(insects)), insects);
  // The mean insect-goal distance from tracked poses is close to the true one.
  double truth_sum = 0;
  std::size_t n = 0;
  const auto& goal = r.cfg.config.world().goal();
  for (std::uint32_t f = 1; f <= kIterations; ++f) {
    const auto it = r.truth.find({wire::kInsectEntityId, 1, f});
    if (it == r.truth.end()) continue;
    truth_sum += std::hypot(it->second.x_mm - goal.x_mm(), it->second.y_mm - goal.y_mm());
    ++n;
  }
  ASSERT_EQ(n, kIterations);
  ASSERT_TRUE(r.record);
  EXPECT_NEAR(r.record->mean_insect_goal_distance_mm, truth_sum / kIterations, 3.0);
}

TEST_F(PerceptionLoop, HeadlessViewerDrawsRobotsWhereTheyWere) {
  const LoopRun& r = *g_run;
  EXPECT_EQ(r.viewer_exit, 0) << r.viewer_log;
  const ArenaView view(r.cfg.config.world(), kScale);
  std::size_t checked = 0;
  fs::path last_file;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(r.dir / "shots")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    unsigned episode = 0, frame = 0;
    ASSERT_EQ(std::sscanf(file.filename().c_str(), "view_e%u_f%u.png", &episode, &frame), 2)
        << file;
    const cv::Mat img = cv::imread(file.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << file;
    ASSERT_EQ(img.size(), view.ImageSize());
    last_file = file;
    bool all = true;
    for (std::int32_t id = 1; id <= static_cast<std::int32_t>(kAgents); ++id) {
      const auto it = r.poses.find({id, episode, frame});
      if (it == r.poses.end()) {
        all = false;
        continue;
      }
      const cv::Point px = view.ToPixel(Vec2(it->second.x_mm, it->second.y_mm));
      EXPECT_EQ(img.at<cv::Vec3b>(px), ArenaView::RobotColour(id))
          << file.filename() << ": robot " << id << " at " << px;
      // Where the robot was at frame 0 shows no robot-coloured pixel once it has moved away.
      const auto start = r.poses.find({id, episode, 0});
      if (start != r.poses.end() && std::hypot(start->second.x_mm - it->second.x_mm,
                                               start->second.y_mm - it->second.y_mm) > 120) {
        const cv::Point old = view.ToPixel(Vec2(start->second.x_mm, start->second.y_mm));
        EXPECT_NE(img.at<cv::Vec3b>(old), ArenaView::RobotColour(id)) << file.filename();
      }
    }
    if (all) ++checked;
  }
  EXPECT_GE(checked, 10u) << files.size() << " snapshots";
  // The video holds the same views: its last frame is the last snapshot (MJPG, so nearly).
  cv::VideoCapture video((r.dir / "view.avi").string());
  ASSERT_TRUE(video.isOpened());
  cv::Mat frame, last;
  int count = 0;
  while (video.read(frame)) {
    last = frame.clone();
    ++count;
  }
  EXPECT_EQ(static_cast<std::size_t>(count), files.size());
  ASSERT_FALSE(last.empty());
  const cv::Mat png = cv::imread(last_file.string(), cv::IMREAD_COLOR);
  EXPECT_LT(cv::norm(last, png, cv::NORM_L1) / static_cast<double>(png.total() * 3), 4.0);
}

}  // namespace
}  // namespace brids::perception
