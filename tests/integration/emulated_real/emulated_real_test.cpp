// The "emulated real" deployment over real processes on one machine without robots:
// brids_launch runs deploy/config/emulated_real.pbtxt (one brids_epuck_emulator per robot on a
// pty, the bridge driving them byte for byte, the world-only simulator, the tracker in the
// loop, 3 agents, the coordinator) for one short real-time episode, and this process watches
// the bus as an independent DDS participant. Then the world-only simulator alone against
// emulated poses written from here: good ones applied as given, bad ones rejected by robot.
// Domain ids 154..156.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <tuple>

#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;

const std::filesystem::path kConfig = kModeConfigs / "emulated_real.pbtxt";
constexpr std::uint32_t kAgents = 3;

using Key = std::tuple<std::int32_t, std::uint32_t, std::uint32_t>;  // entity, episode, frame

// Everything the run writes that this test checks, with deep histories.
struct Bus {
  explicit Bus(const dds::Participant& p)
      : poses(p, dds::kPoseTopic, DeepHistory()),
        truth(p, dds::kTruthTopic, DeepHistory()),
        robot_truth(p, dds::kRobotTruthTopic, DeepHistory()),
        frames(p, dds::kFrameTopic, DeepHistory()),
        actions(p, dds::kActionTopic, DeepHistory()),
        telemetry(p, dds::kTelemetryTopic, DeepHistory()),
        stats(p, dds::kEpisodeStatsTopic, DeepHistory()),
        collector(p) {}
  void Poll() {
    for (auto& s : poses.Take()) {
      if (s.info.valid) pose_of[{s.data.entity_id, s.data.episode, s.data.frame}] = s.data;
    }
    for (auto& s : truth.Take()) {
      if (s.info.valid) truth_of[{s.data.entity_id, s.data.episode, s.data.frame}] = s.data;
    }
    for (auto& s : robot_truth.Take()) {
      if (s.info.valid) emulated[s.data.entity_id].push_back(s.data);
    }
    for (auto& s : frames.Take()) {
      if (s.info.valid) frame_log.push_back(s.data);
    }
    for (auto& s : actions.Take()) {
      if (s.info.valid && s.data.episode > 0) ++actions_of[s.data.agent_id];
    }
    for (auto& s : telemetry.Take()) {
      if (s.info.valid) steps_of[s.data.robot_id].insert({s.data.left_steps, s.data.right_steps});
    }
    for (auto& s : stats.Take()) {
      if (s.info.valid && s.data.episode > 0) stats_of[s.data.agent_id] = s.data;
    }
    collector.Poll();
  }
  dds::Reader<wire::Pose> poses, truth, robot_truth;
  dds::Reader<wire::Frame> frames;
  dds::Reader<wire::Action> actions;
  dds::Reader<wire::Telemetry> telemetry;
  dds::Reader<wire::EpisodeStats> stats;
  Collector collector;
  std::map<Key, wire::Pose> pose_of, truth_of;
  std::map<std::int32_t, std::vector<wire::Pose>> emulated;  // by robot, in order
  std::vector<wire::Frame> frame_log;
  std::map<std::int32_t, std::size_t> actions_of;
  std::map<std::int32_t, std::set<std::pair<std::int32_t, std::int32_t>>> steps_of;
  std::map<std::int32_t, wire::EpisodeStats> stats_of;
};

double Distance(const wire::Pose& a, const wire::Pose& b) {
  return std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
}

TEST(EmulatedReal, OneRealTimeEpisodeThroughTheBridgeEmulatorsAndTheTracker) {
  const auto dir = TestDir("emulated_real");
  constexpr std::uint32_t kIterations = 60;  // 6 s of 0.1 s frames
  const std::vector<std::string> overrides{"runtime.domain_id=154",
                                           "episode.episodes=1",
                                           "episode.iterations=" + std::to_string(kIterations),
                                           "runtime.auto_start=true",
                                           "runtime.episode_timeout_s=0",
                                           "run.out_dir=out/er",
                                           RobotsIn(kConfig, dir)};
  ModeObserver obs(kConfig, overrides);
  Bus bus(obs.participant);
  const auto started = dds::Clock::now();
  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);
  ASSERT_TRUE(PollUntil(
      bus, [&] { return bus.collector.collected().records.count(1) != 0; }, 90s))
      << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  const double seconds = std::chrono::duration<double>(dds::Clock::now() - started).count();
  bus.Poll();
  const std::string log = launch.Log();

  // The coordinator recorded the episode with every agent, to the iteration cap: the tracker's
  // final frame, the first it tracked at or past the cap (it skips frames it cannot keep up with).
  const wire::EpisodeRecord& record = bus.collector.collected().records.at(1);
  EXPECT_GE(record.iterations, kIterations);
  EXPECT_LE(record.iterations, kIterations + 10);
  EXPECT_EQ(record.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_TRUE(record.absent_agent_ids.empty());
  EXPECT_EQ(record.scores.size(), kAgents);

  for (std::int32_t id = 1; id <= static_cast<std::int32_t>(kAgents); ++id) {
    SCOPED_TRACE("robot " + std::to_string(id));
    // Every agent acted and learned (its statistics cover its scored decisions).
    EXPECT_GE(bus.actions_of[id], 3u);
    ASSERT_EQ(bus.stats_of.count(id), 1u);
    EXPECT_GE(bus.stats_of.at(id).iterations, 3u);
    // ... through the bridge: the emulator's wheels turned (its step counters, as the bridge
    // read them back; they start at 0) and its true pose changed.
    std::int32_t steps = 0;
    for (const auto& [l, r] : bus.steps_of[id]) steps = std::max(steps, std::abs(l) + std::abs(r));
    EXPECT_GE(steps, 100) << "wheel steps";
    const auto& path = bus.emulated[id];
    ASSERT_GE(path.size(), 10u);
    double moved = 0, turned = 0, length = 0;
    for (std::size_t k = 0; k < path.size(); ++k) {
      moved = std::max(moved, Distance(path[k], path.front()));
      turned = std::max(turned, std::abs(std::remainder(path[k].theta_rad - path[0].theta_rad,
                                                        2 * std::acos(-1.0))));
      if (k > 0) length += Distance(path[k], path[k - 1]);
    }
    EXPECT_TRUE(moved > 5.0 || turned > 0.2) << "moved " << moved << " mm, turned " << turned;
    std::printf("robot %d: %d wheel steps, path %.1f mm, at most %.1f mm from its start\n", id,
                steps, length, moved);
    EXPECT_NE(log.find("robot " + std::to_string(id) + ": driving"), std::string::npos) << log;
  }

  // The world-only simulator's truth for robot i in frame k is exactly a pose robot i's
  // emulator wrote; the tracker's pose of frame k agrees with it.
  std::size_t compared = 0;
  double worst = 0, sum_sq = 0;
  for (const auto& [key, tracked] : bus.pose_of) {
    const auto [entity, episode, frame] = key;
    EXPECT_EQ(tracked.source, wire::PoseSource::kTracker) << "entity " << entity;
    if (entity < 1 || entity > static_cast<std::int32_t>(kAgents) || episode != 1) continue;
    const auto truth = bus.truth_of.find(key);
    if (truth == bus.truth_of.end()) continue;
    const auto& path = bus.emulated[entity];
    const bool emulated = std::any_of(path.begin(), path.end(), [&](const wire::Pose& p) {
      return p.x_mm == truth->second.x_mm && p.y_mm == truth->second.y_mm;
    });
    EXPECT_TRUE(emulated) << "robot " << entity << " frame " << frame
                          << ": the simulator's truth is no pose of its emulator";
    const double e = Distance(tracked, truth->second);
    worst = std::max(worst, e);
    sum_sq += e * e;
    ++compared;
  }
  ASSERT_GE(compared, 3u * 5u) << "too few tracked frames";
  EXPECT_LE(worst, 5.0) << "tracked vs emulated, worst of " << compared << " poses";
  EXPECT_LE(std::sqrt(sum_sq / static_cast<double>(compared)), 1.0);

  // The learners saw what they see on any backend: frames from the frame writer (here the
  // tracker), ordered, the last one truncated at the cap; no pose from the simulator. (After
  // the coordinator's exit the auto-starting simulator may begin an episode of its own.)
  std::vector<wire::Frame> frames;
  for (const auto& f : bus.frame_log) {
    if (f.episode == 1) frames.push_back(f);
  }
  ASSERT_FALSE(frames.empty());
  for (std::size_t k = 1; k < frames.size(); ++k) {
    EXPECT_GE(frames[k].number, frames[k - 1].number);
  }
  // The first final frame is the recorded one (the free-running simulator may have stepped
  // once or twice more before it saw it, and the tracker marks those final too).
  const auto last = std::find_if(frames.begin(), frames.end(),
                                 [](const wire::Frame& f) { return f.truncated || f.terminated; });
  ASSERT_NE(last, frames.end());
  EXPECT_TRUE(last->truncated);
  EXPECT_EQ(last->number, record.iterations);
  EXPECT_EQ(Count(log, "] rejected "), 0u) << log;
  std::printf("emulated real: %.1f s, %zu tracked robot poses compared, worst %.2f mm\n", seconds,
              compared, worst);
}

// The world-only simulator alone (emulated poses from this process, not in the loop: it
// publishes brids/pose itself, the "emulators' poses" variant).
TEST(EmulatedReal, WorldOnlySimulatorAppliesEmulatedPosesAndRejectsBadOnesByRobot) {
  const auto dir = TestDir("world_only");
  const std::vector<std::string> overrides{"runtime.domain_id=155", "runtime.auto_start=true",
                                           "perception.in_the_loop=false",
                                           "episode.iterations=100000"};
  ModeObserver obs(kConfig, overrides);
  dds::Writer<wire::Pose> emulators(obs.participant, dds::kRobotTruthTopic);
  dds::Reader<wire::Pose> poses(obs.participant, dds::kPoseTopic, DeepHistory());
  std::map<std::int32_t, wire::Pose> latest;
  auto poll = [&] {
    for (auto& s : poses.Take()) {
      if (s.info.valid) latest[s.data.entity_id] = s.data;
    }
  };
  auto robot = [](std::int32_t id, double x, double y) {
    return wire::Pose{.entity_id = id, .x_mm = x, .y_mm = y, .theta_rad = 0.5};
  };
  Process sim(NodeArgv("brids_simulator", kConfig, overrides, {"--world-only"}),
              dir / "simulator.log", dir);
  ASSERT_TRUE(sim.WaitForLog("world-only: robots 1..3", dds::In(30s))) << sim.Log();
  ASSERT_TRUE(emulators.WaitForReaders(1, dds::In(30s))) << sim.Log();
  // Until every robot has a pose, no frame.
  emulators.Write(robot(1, 300, 550));
  emulators.Write(robot(2, 600, 723.2));
  ASSERT_TRUE(sim.WaitForLog("still waiting for the emulated poses of robots 3", dds::In(30s)))
      << sim.Log();
  poll();
  EXPECT_TRUE(latest.empty());
  emulators.Write(robot(3, 600, 376.8));
  ASSERT_TRUE(sim.WaitForLog("simulator ready", dds::In(30s))) << sim.Log();
  const auto at = [&](std::int32_t id, double x, double y) {
    return dds::internal::PollUntil(
        [&] {
          poll();
          const auto it = latest.find(id);
          return it != latest.end() && it->second.x_mm == x && it->second.y_mm == y;
        },
        dds::In(20s), 2ms);
  };
  ASSERT_TRUE(at(3, 600, 376.8)) << sim.Log();
  EXPECT_TRUE(at(1, 300, 550));
  EXPECT_EQ(latest.at(2).source, wire::PoseSource::kSim);
  EXPECT_EQ(latest.at(wire::kInsectEntityId).kind, wire::EntityKind::kInsect);

  // Bad poses: rejected, naming the robot, and not applied (the last good pose stays).
  emulators.Write(robot(2, std::numeric_limits<double>::quiet_NaN(), 700));
  emulators.Write(robot(3, 5000, 376.8));
  emulators.Write(robot(9, 1000, 1000));
  ASSERT_TRUE(sim.WaitForLog("rejected emulated pose of robot 2 on brids/robot_truth: non-finite",
                             dds::In(20s)))
      << sim.Log();
  ASSERT_TRUE(
      sim.WaitForLog("rejected emulated pose of robot 3 on brids/robot_truth: (5000, "
                     "377) mm is outside the",
                     dds::In(20s)))
      << sim.Log();
  ASSERT_TRUE(
      sim.WaitForLog("rejected emulated pose of robot 9 on brids/robot_truth: robot id "
                     "not in this deployment (1..3)",
                     dds::In(20s)))
      << sim.Log();
  EXPECT_NE(sim.Log().find("[3 rejected]"), std::string::npos) << sim.Log();
  poll();
  const std::uint32_t after = latest.at(2).frame;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        poll();
        return latest.at(2).frame > after + 2;
      },
      dds::In(20s), 2ms));
  EXPECT_EQ(latest.at(2).x_mm, 600);
  EXPECT_EQ(latest.at(2).y_mm, 723.2);
  EXPECT_EQ(latest.at(3).x_mm, 600);
  EXPECT_EQ(latest.count(9), 0u);
  // A good pose after them is applied as given.
  emulators.Write(robot(2, 800, 900));
  EXPECT_TRUE(at(2, 800, 900)) << sim.Log();
  EXPECT_EQ(sim.Stop(dds::In(20s)), 0) << sim.Log();
}

TEST(EmulatedReal, WorldOnlyOutsideRealTimeIsAConfigurationError) {
  const auto dir = TestDir("world_only_lockstep");
  Process sim(NodeArgv("brids_simulator", kConfig,
                       {"runtime.domain_id=156", "runtime.mode=LOCKSTEP"}, {"--world-only"}),
              dir / "simulator.log", dir);
  EXPECT_EQ(ExitCode(sim.Wait(dds::In(30s))), 2) << sim.Log();
  EXPECT_NE(sim.Log().find("--world-only: needs runtime.mode REAL_TIME"), std::string::npos)
      << sim.Log();
}

}  // namespace
}  // namespace brids::lockstep
