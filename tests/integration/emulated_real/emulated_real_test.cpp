// The "emulated real" deployment over real processes on one machine without robots:
// brids_launch runs deploy/config/emulated_real.pbtxt (one brids_epuck_emulator per robot on a
// pty, the bridge driving them byte for byte, the world-only simulator, the tracker in the
// loop, 3 agents, the coordinator) for one short real-time episode, and this process watches
// the bus as an independent DDS participant. Then the world-only simulator alone against
// emulated poses written from here: good ones applied as given, bad ones rejected by robot.
// And the tracker killed with SIGKILL and restarted: the bridge's watchdog stops the emulated
// robots, everything resumes when the poses return. Domain ids 154..157.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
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
  const auto overrides = OneEmulatedEpisode(kConfig, 154, kIterations, dir);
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
  // A frame's poses are written one by one, robots first: wait for the insect's too.
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        poll();
        return latest.count(2) != 0 && latest.count(wire::kInsectEntityId) != 0;
      },
      dds::In(20s), 2ms))
      << sim.Log();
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

// The "truth <id> <x> <y> <theta> <left> <right> <t ns>" lines an emulator prints on stdout (its
// wheel speeds as the firmware applies them, every 5 ms), read from its log as they come, each
// at the emulator's own steady-clock time t (the same clock as this process's dds::Clock), so
// how late this process reads the file does not count.
class WheelLog {
 public:
  struct Sample {
    dds::Clock::time_point at;
    int left, right;
    [[nodiscard]] bool moving() const { return left != 0 || right != 0; }
  };
  explicit WheelLog(std::filesystem::path file) : file_(std::move(file)) {}
  void Poll() {
    std::ifstream in(file_);
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto end = chunk.rfind('\n');
    if (end == std::string::npos) return;
    offset_ += end + 1;
    std::istringstream lines(chunk.substr(0, end + 1));
    for (std::string line; std::getline(lines, line);) {
      int id = 0, left = 0, right = 0;
      double x = 0, y = 0, theta = 0;
      long long t_ns = 0;
      if (std::sscanf(line.c_str(), "truth %d %lf %lf %lf %d %d %lld", &id, &x, &y, &theta, &left,
                      &right, &t_ns) == 7) {
        samples_.push_back({dds::Clock::time_point(std::chrono::nanoseconds(t_ns)), left, right});
      }
    }
  }
  [[nodiscard]] const std::vector<Sample>& samples() const { return samples_; }
  [[nodiscard]] bool moving() const { return !samples_.empty() && samples_.back().moving(); }
  // The time of the first sample at or after 'from' from which on every sample read is
  // stopped; none while the wheels turn in the last sample read.
  [[nodiscard]] std::optional<dds::Clock::time_point> StoppedFrom(
      dds::Clock::time_point from) const {
    std::optional<dds::Clock::time_point> stopped;
    for (const Sample& s : samples_) {
      if (s.at < from) continue;
      if (s.moving()) {
        stopped.reset();
      } else if (!stopped) {
        stopped = s.at;
      }
    }
    return stopped;
  }
  // The emulator's time of the last sample read (it still reports).
  [[nodiscard]] dds::Clock::time_point last() const {
    return samples_.empty() ? dds::Clock::time_point{} : samples_.back().at;
  }

 private:
  std::filesystem::path file_;
  std::size_t offset_ = 0;
  std::vector<Sample> samples_;
};

// The tracker (the pose source of the emulated real deployment) killed with SIGKILL while the
// agents drive the emulated robots through the bridge: within the bridge's watchdog time
// (bridge.timeouts.watchdog_s, 1 s in this config) + 100 ms every robot's wheels are stopped,
// as its emulator reports them, and stay stopped while the poses are gone (the agents' last
// targets are 200 mm away, ~2 s of driving: only the watchdog stops them this early); a new
// tracker process brings the poses back, every robot drives again, the agents act again and
// the coordinator completes the episode with all of them. The emulators and the tracker run as
// processes of this test (the emulators print their wheel speeds every 5 ms), the rest under
// brids_launch. Domain 157.
TEST(EmulatedReal, TrackerKilledTheBridgeWatchdogStopsTheRobotsAndAllResumeWhenPosesReturn) {
  const auto dir = TestDir("emulated_real_watchdog");
  constexpr std::uint32_t kIterations = 300;  // 30 s of 0.1 s frames: long enough for the outage
  const auto overrides =
      OneEmulatedEpisode(kConfig, 157, kIterations, dir,
                         {"episode.end_on_arrival=false", "learning.actions.step_mm=200"});
  ModeObserver obs(kConfig, overrides);
  Bus bus(obs.participant);
  const double watchdog_s = obs.cfg.config.bridge().timeouts().watchdog_s();
  const auto budget = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(watchdog_s + 0.1));

  // The emulators as the launcher would start them (the config's arguments), printing their
  // wheel speeds every 5 ms.
  std::vector<std::unique_ptr<Process>> emulators;
  std::map<std::int32_t, WheelLog> wheels;
  for (const auto& node : obs.cfg.config.runtime().launch().node()) {
    if (node.kind() != "epuck_emulator") continue;
    const auto id = static_cast<std::int32_t>(node.first_id());
    std::vector<std::string> extra{"--node-name", "epuck_emulator-" + std::to_string(id)};
    for (const std::string& a : node.args()) {
      if (a.rfind("--truth-period-ms", 0) == 0) continue;
      extra.push_back(a == "--robot-id={id}" ? "--robot-id=" + std::to_string(id) : a);
    }
    extra.push_back("--truth-period-ms=5");
    const auto log = dir / ("emulator" + std::to_string(id) + ".log");
    emulators.push_back(std::make_unique<Process>(
        NodeArgv("brids_epuck_emulator", kConfig, overrides, extra), log, dir));
    wheels.emplace(id, WheelLog(log));
  }
  ASSERT_EQ(wheels.size(), kAgents);
  const auto poll = [&] {
    bus.Poll();
    for (auto& [id, w] : wheels) w.Poll();
  };
  Process nodes(NodeArgv("brids_launch", kConfig, overrides,
                         {"--only", "simulator,bridge,agent,coordinator"}),
                dir / "nodes.log", dir);
  const auto tracker_argv = NodeArgv("brids_tracker", kConfig, overrides);
  auto tracker = std::make_unique<Process>(tracker_argv, dir / "tracker1.log", dir);
  const auto logs = [&] {
    std::string all = nodes.Log() + tracker->Log();
    for (auto& e : emulators) all += e->Log();
    return all;
  };
  const auto all_moving = [&] {
    return std::all_of(wheels.begin(), wheels.end(),
                       [](const auto& w) { return w.second.moving(); });
  };

  // Every agent acts through the bridge; then the tracker is killed while every robot drives.
  ASSERT_TRUE(PollUntil(
      bus,
      [&] {
        poll();
        return bus.actions_of.size() == kAgents && all_moving();
      },
      120s))
      << logs();
  const std::size_t at_kill = nodes.Log().size();
  const auto killed = dds::Clock::now();
  ASSERT_EQ(::kill(tracker->pid(), SIGKILL), 0);
  EXPECT_EQ(ExitCode(tracker->Wait(dds::In(10s))), 128 + SIGKILL);
  // Watched for the budget and 1.5 s more (until every emulator has reported past that):
  // every robot stopped within the budget, and stayed stopped.
  const auto watched = killed + budget + 1500ms;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        poll();
        return std::all_of(wheels.begin(), wheels.end(),
                           [&](const auto& w) { return w.second.last() >= watched; });
      },
      watched + 5s, 2ms))
      << "an emulator stopped reporting\n"
      << logs();
  double worst_stop_s = 0;
  for (const auto& [id, w] : wheels) {
    SCOPED_TRACE("robot " + std::to_string(id));
    const auto stopped = w.StoppedFrom(killed);
    ASSERT_TRUE(stopped) << "the wheels still turn " << watchdog_s + 1.6 << " s after the kill\n"
                         << logs();
    const double s = std::chrono::duration<double>(*stopped - killed).count();
    worst_stop_s = std::max(worst_stop_s, s);
    EXPECT_LE(*stopped, killed + budget) << "stopped " << s << " s after the kill";
    const std::string after = nodes.Log().substr(at_kill);
    EXPECT_NE(after.find("robot " + std::to_string(id) + ": motors stopped (no fresh"),
              std::string::npos)
        << after;
  }
  std::printf("tracker killed: every robot's wheels stopped within %.3f s (watchdog %.1f s)\n",
              worst_stop_s, watchdog_s);

  // A new tracker: the poses return, every robot drives again and every agent acts again.
  const std::size_t at_restart = nodes.Log().size();
  const auto restarted = dds::Clock::now();
  bus.actions_of.clear();
  tracker = std::make_unique<Process>(tracker_argv, dir / "tracker2.log", dir);
  std::map<std::int32_t, double> moved_after;
  ASSERT_TRUE(PollUntil(
      bus,
      [&] {
        poll();
        for (const auto& [id, w] : wheels) {
          if (w.moving() && moved_after.count(id) == 0)
            moved_after[id] = std::chrono::duration<double>(dds::Clock::now() - restarted).count();
        }
        return moved_after.size() == kAgents && bus.actions_of.size() == kAgents;
      },
      90s))
      << logs();
  const std::string resumed = nodes.Log().substr(at_restart);
  for (std::int32_t id = 1; id <= static_cast<std::int32_t>(kAgents); ++id) {
    const std::string n = std::to_string(id);
    EXPECT_NE(resumed.find("[agent-" + n + "] episode 1: poses again after"), std::string::npos)
        << resumed;
    EXPECT_NE(resumed.find("robot " + n + ": driving"), std::string::npos) << resumed;
  }
  double slowest = 0;
  for (const auto& [id, s] : moved_after) slowest = std::max(slowest, s);
  std::printf("tracker restarted: every robot drove again within %.2f s\n", slowest);

  // The episode goes on to its end and is recorded with every agent.
  ASSERT_TRUE(PollUntil(
      bus, [&] { return bus.collector.collected().records.count(1) != 0; }, 90s))
      << logs();
  const wire::EpisodeRecord& record = bus.collector.collected().records.at(1);
  EXPECT_GE(record.iterations, kIterations);
  EXPECT_EQ(record.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_TRUE(record.absent_agent_ids.empty());
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(30s))), 0) << nodes.Log();
  EXPECT_EQ(Count(logs(), "] rejected "), 0u) << logs();
  EXPECT_EQ(tracker->Stop(dds::In(20s)), 0) << tracker->Log();
  for (auto& e : emulators) EXPECT_EQ(e->Stop(dds::In(20s)), 0) << e->Log();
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
