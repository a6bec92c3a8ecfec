// Lockstep runs over real processes — brids_launch starting the simulator, the agents and the
// coordinator — observed from this process as a DDS participant, and compared exactly with
// the in-process run of the same configuration and seed. Domain ids 100..109.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/frame_poses.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfigs = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config";

std::vector<std::string> LaunchArgv(const fs::path& config,
                                    const std::vector<std::string>& overrides,
                                    const std::string& only = "") {
  auto argv = NodeArgv("brids_launch", config, overrides);
  if (!only.empty()) {
    argv.push_back("--only");
    argv.push_back(only);
  }
  return argv;
}

// This process on the run's domain, with the Cyclone XML the nodes generate.
struct Observer {
  Observer(const fs::path& config, const std::vector<std::string>& overrides)
      : cfg(config::LoadConfig(config, overrides)),
        domain(cfg.config.runtime().domain_id(), dds::CycloneXml(cfg.config.runtime().network())),
        participant(domain, "lockstep-test"),
        collector(participant) {}
  config::LoadedConfig cfg;
  dds::Domain domain;
  dds::Participant participant;
  Collector collector;
};

std::vector<std::string> Overrides(int domain, std::vector<std::string> more) {
  more.insert(more.begin(), "runtime.domain_id=" + std::to_string(domain));
  return more;
}

using FrameId = std::pair<std::uint32_t, std::uint32_t>;  // (episode, number)

// A brids/frame reader of this process keeping the last 'depth' frames.
dds::Reader<wire::Frame> DeepFrames(const Observer& obs, std::int32_t depth) {
  dds::QosOptions deep;
  deep.history_depth = depth;
  return dds::Reader<wire::Frame>(obs.participant, dds::kFrameTopic, deep);
}

// This process as an operator's console (source 300): engages the e-stop, clears it. False
// when the simulator's reader is not matched within 10 s.
struct Console {
  explicit Console(const dds::Participant& p)
      : estop(p, dds::kEStopTopic), commands(p, dds::kOperatorTopic) {}
  bool Engage(const std::string& reason) {
    if (!estop.WaitForReaders(1, dds::In(10s))) return false;
    estop.Write({.source_id = 300, .reason = reason, .stamp_ns = dds::StampNowNs()});
    return true;
  }
  bool Clear() {
    if (!commands.WaitForReaders(1, dds::In(10s))) return false;
    commands.Write({.command = wire::OperatorCommandKind::kClearEstop,
                    .source_id = 300,
                    .stamp_ns = dds::StampNowNs()});
    return true;
  }
  dds::Writer<wire::EStop> estop;
  dds::Writer<wire::OperatorCommand> commands;
};

TEST(Lockstep, DistributedRunEqualsInProcessRun) {
  const auto dir = TestDir("same_answer");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(100, {"episode.iterations=200"});
  Observer obs(config, overrides);
  const auto start = dds::Clock::now();
  Process launch(LaunchArgv(config, overrides), dir / "launch.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(5, 3, dds::In(90s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  std::printf("distributed run, 3 agents, 5 x 200: %.2f s\n",
              std::chrono::duration<double>(dds::Clock::now() - start).count());
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
  // The comparison sees a difference: another seed's in-process run differs.
  auto other_seed = overrides;
  other_seed.push_back("run.seed=2");
  EXPECT_NE(CompareWithInProcess(obs.collector.collected(), config, other_seed), "");
  const std::string log = launch.Log();
  EXPECT_NE(log.find("BRIDS distributed run"), std::string::npos) << log;
  EXPECT_EQ(Count(log, "rejected"), 0u) << log;
}

// The state's teammate dimension (learning.state.teammate_bearings): each agent reads the other
// robots' poses of its frame, as the in-process runner hands them over; the same numbers. Without
// them every state has bin "no teammate" and the tables differ from the in-process run's.
TEST(Lockstep, DistributedRunWithTheTeammateStateEqualsInProcessRun) {
  const auto dir = TestDir("same_answer_teammates");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(
      109, {"episode.iterations=200", "episode.episodes=3", "learning.state.teammate_bearings=4",
            "learning.state.teammate_radius_mm=300"});
  Observer obs(config, overrides);
  Process launch(LaunchArgv(config, overrides), dir / "launch.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(3, 3, dds::In(90s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
  EXPECT_EQ(Count(launch.Log(), "rejected"), 0u) << launch.Log();
}

TEST(Lockstep, TenAgentsCompleteEveryEpisode) {
  const auto dir = TestDir("ten_agents");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides =
      Overrides(101, {"episode.agents=10", "episode.iterations=150", "episode.episodes=3"});
  Observer obs(config, overrides);
  Process launch(LaunchArgv(config, overrides), dir / "launch.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(3, 10, dds::In(100s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  for (const auto& [episode, r] : obs.collector.collected().records) {
    EXPECT_EQ(r.scores.size(), 10u) << "episode " << episode;
    EXPECT_EQ(r.live_agent_ids.size(), 10u) << "episode " << episode;
  }
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
}

// Agents 1 and 2 first: the coordinator must wait; agent 3 joins later; a reader joining
// after episode 1 gets every learner's current merged table (transient-local).
TEST(Lockstep, LateJoiningAgentAndLateReader) {
  const auto dir = TestDir("late_join");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(102, {"episode.iterations=200"});
  Observer obs(config, overrides);
  dds::Reader<wire::EpisodeControl> control(obs.participant, dds::kEpisodeTopic);
  Process first(LaunchArgv(config, overrides, "simulator,coordinator,agent:1,agent:2"),
                dir / "first.log", dir);
  ASSERT_TRUE(first.WaitForLog("waiting for the deployment: 2 of 3 agents", dds::In(60s)))
      << first.Log();
  ASSERT_TRUE(control.WaitForWriters(1, dds::In(20s)));
  const auto joined_ns = dds::StampNowNs();
  Process late(LaunchArgv(config, overrides, "agent:3"), dir / "late.log", dir);
  std::int64_t started_ns = 0;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (const auto& s : control.Take()) {
          if (s.info.valid && s.data.episode == 1 && s.data.phase == wire::EpisodePhase::kStart) {
            started_ns = s.info.source_timestamp_ns;
          }
        }
        return started_ns != 0;
      },
      dds::In(60s), 5ms))
      << first.Log() << late.Log();
  // START 1 was written only after agent 3 was started.
  EXPECT_GE(started_ns, joined_ns);

  // A late reader: its own participant, created after episode 1's tables were published.
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        obs.collector.Poll();
        return obs.collector.collected().merged.count({3, 1}) != 0;
      },
      dds::In(60s), 5ms))
      << first.Log();
  {
    dds::Participant late_participant(obs.domain, "late-reader");
    dds::Reader<wire::MergedQTable> merged(late_participant, dds::kMergedQTableTopic);
    Collected got;  // by learner: the shared table counts for each of its sources
    ASSERT_TRUE(dds::internal::PollUntil(
        [&] {
          for (auto& s : merged.Take()) {
            if (s.info.valid) got.Add(s.data);
          }
          std::set<std::int32_t> learners;
          for (const auto& [key, m] : got.merged) learners.insert(key.first);
          return learners.size() == 3;
        },
        dds::In(20s), 5ms));
    for (const auto& [key, m] : got.merged) {
      EXPECT_GE(m.episode, 1u);
      ASSERT_TRUE(dds::internal::PollUntil(
          [&] {
            obs.collector.Poll();
            return obs.collector.collected().merged.count(key) != 0;
          },
          dds::In(20s), 5ms));
      EXPECT_EQ(m, obs.collector.collected().merged.at(key))
          << "agent " << key.first << " episode " << m.episode;
    }
  }
  ASSERT_TRUE(obs.collector.WaitComplete(5, 3, dds::In(90s))) << first.Log();
  EXPECT_EQ(ExitCode(first.Wait(dds::In(30s))), 0) << first.Log();
  EXPECT_EQ(late.Stop(dds::In(20s)), 128 + SIGTERM) << late.Log();
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
}

// An agent that joins after frame 0 was written (here: the coordinator starts early because
// this process holds a third statistics writer) gets frame 0 when the simulator publishes it
// again; the agents that already acted on it do not act twice: same numbers as in-process.
TEST(Lockstep, AgentJoiningAfterFrameZeroGetsItAgain) {
  const auto dir = TestDir("after_frame_zero");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(106, {"episode.iterations=200", "episode.episodes=3"});
  Observer obs(config, overrides);
  dds::QosOptions agent3;
  agent3.user_data = dds::AgentLabel(3);  // as agent 3's own writer: the coordinator counts it
  dds::Writer<wire::EpisodeStats> stand_in(obs.participant, dds::kEpisodeStatsTopic, agent3);
  dds::Reader<wire::Frame> frames(obs.participant, dds::kFrameTopic);
  Process first(LaunchArgv(config, overrides, "simulator,coordinator,agent:1,agent:2"),
                dir / "first.log", dir);
  int frame_zero = 0;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (const auto& f : frames.Take()) {
          frame_zero += f.info.valid && f.data.episode == 1 && f.data.number == 0 ? 1 : 0;
        }
        return frame_zero >= 2;  // written, then written again while agent 3 is missing
      },
      dds::In(60s), 5ms))
      << first.Log();
  Process late(LaunchArgv(config, overrides, "agent:3"), dir / "late.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(3, 3, dds::In(90s))) << first.Log() << late.Log();
  EXPECT_EQ(ExitCode(first.Wait(dds::In(30s))), 0) << first.Log();
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
}

// The other side of a frame published again: an agent whose action never reached the
// simulator (written before the simulator's reader matched its writer: the agent's wait for
// one action reader can be met by an observer's) writes the same action again when the frame
// comes again, without a second learning step. This process plays the simulator's part.
TEST(Lockstep, AgentWritesItsActionAgainWhenItsFrameIsPublishedAgain) {
  const auto dir = TestDir("action_again");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(107, {"episode.iterations=200"});
  Observer obs(config, overrides);
  dds::Writer<wire::EpisodeControl> control(obs.participant, dds::kEpisodeTopic);
  dds::Writer<wire::Frame> frames(obs.participant, dds::kFrameTopic);
  dds::QosOptions deep;
  deep.history_depth = 1000;
  dds::Reader<wire::Action> actions(obs.participant, dds::kActionTopic, deep);
  dds::Reader<wire::QTable> tables(obs.participant, dds::kQTableTopic, deep);
  auto argv = NodeArgv("brids_agent", config, overrides);
  argv.insert(argv.end(), {"--agent-id", "1"});
  Process agent(argv, dir / "agent.log", dir);
  ASSERT_TRUE(agent.WaitForLog("agent 1 ready", dds::In(30s))) << agent.Log();
  ASSERT_TRUE(frames.WaitForReaders(1, dds::In(30s))) << agent.Log();
  ASSERT_TRUE(actions.WaitForWriters(1, dds::In(30s))) << agent.Log();
  ASSERT_TRUE(control.WaitForReaders(1, dds::In(30s))) << agent.Log();
  wire::EpisodeControl start;
  start.episode = 1;
  start.seed = 7;
  start.agent_ids = {1};
  control.Write(start);

  // Frame n of episode 1, carrying its poses: the robot at (x, y), the insect still at
  // (1000, 900).
  const auto publish = [&](std::uint32_t n, double x, double y, bool last = false) {
    wire::Frame f{.episode = 1, .number = n, .truncated = last};
    dds::CarryPoses(f, {{.entity_id = 1, .x_mm = x, .y_mm = y, .episode = 1, .frame = n},
                        {.entity_id = wire::kInsectEntityId,
                         .kind = wire::EntityKind::kInsect,
                         .x_mm = 1000,
                         .y_mm = 900,
                         .episode = 1,
                         .frame = n}});
    frames.Write(f);
  };
  std::vector<wire::Action> seen;
  const auto actions_of = [&](std::uint32_t frame, std::size_t count) {
    return dds::internal::PollUntil(
        [&] {
          for (const auto& s : actions.Take()) {
            if (s.info.valid) seen.push_back(s.data);
          }
          return std::count_if(seen.begin(), seen.end(), [&](const wire::Action& a) {
                   return a.frame == frame;
                 }) >= static_cast<std::ptrdiff_t>(count);
        },
        dds::In(20s), 2ms);
  };
  // (A frame that comes before the START waits for it in the agent.)
  publish(0, 500, 500);
  ASSERT_TRUE(actions_of(0, 1)) << agent.Log();
  publish(0, 500, 500);  // again, as the simulator does a second after no action came
  ASSERT_TRUE(actions_of(0, 2)) << agent.Log();
  const wire::Action& a = seen.front();
  for (const wire::Action& again : seen) {
    EXPECT_EQ(again, a) << "the frame's action written again must be the same action";
  }
  EXPECT_NE(agent.Log().find("episode 1 frame 0 published again: its action written again"),
            std::string::npos)
      << agent.Log();

  // The episode goes on: frame 1 (the robot at its target), then the last frame. Its table
  // holds two learning steps (frame 0's action, frame 1's), not three.
  publish(1, a.target_x_mm, a.target_y_mm);
  ASSERT_TRUE(actions_of(1, 1)) << agent.Log();
  publish(2, a.target_x_mm, a.target_y_mm, true);
  std::optional<wire::QTable> table;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (const auto& s : tables.Take()) {
          if (s.info.valid && s.data.agent_id == 1 && s.data.episode == 1) table = s.data;
        }
        return table.has_value();
      },
      dds::In(20s), 2ms))
      << agent.Log();
  EXPECT_EQ(std::accumulate(table->visits.begin(), table->visits.end(), 0u), 2u) << agent.Log();
  EXPECT_EQ(agent.Stop(dds::In(10s)), 0) << agent.Log();
}

// An e-stop pauses the lockstep: the simulator steps no frame while it is latched (no learner
// learns from a frame in which its robot was held), and an operator's CLEAR_ESTOP resumes it
// where it stopped. Frame numbers, not clocks, order the run: it is still the in-process run.
TEST(Lockstep, EStopPausesTheLockstepAndClearingResumesIt) {
  const auto dir = TestDir("estop_pause");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(108, {"episode.iterations=200"});
  Observer obs(config, overrides);
  auto frames = DeepFrames(obs, 1000);
  Console console(obs.participant);
  Process launch(LaunchArgv(config, overrides), dir / "launch.log", dir);
  FrameId latest{0, 0};
  const auto frames_past = [&](FrameId id) {
    for (const auto& s : frames.Take()) {
      if (s.info.valid) latest = std::max(latest, FrameId{s.data.episode, s.data.number});
    }
    return latest > id;
  };
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        return frames_past({1, 20});
      },
      dds::In(60s), 2ms))
      << launch.Log();
  ASSERT_TRUE(console.Engage("lockstep pause test")) << "the simulator's e-stop reader";
  ASSERT_TRUE(launch.WaitForLog("paused at frame", dds::In(20s))) << launch.Log();
  const std::string log = launch.Log();
  FrameId paused{0, 0};
  ASSERT_EQ(
      std::sscanf(log.c_str() + log.find("e-stop latched: episode "),
                  "e-stop latched: episode %u paused at frame %u", &paused.first, &paused.second),
      2)
      << log;
  // Latched: no frame after the paused one, watched for 2 s (the simulator publishes a frame
  // again after 1 s without progress; that must not step it).
  EXPECT_FALSE(dds::internal::PollUntil([&] { return frames_past(paused); }, dds::In(2s), 5ms))
      << "frame " << latest.second << " of episode " << latest.first << " came while latched";

  ASSERT_TRUE(console.Clear()) << "the simulator's operator reader";
  ASSERT_TRUE(dds::internal::PollUntil([&] { return frames_past(paused); }, dds::In(20s), 2ms))
      << launch.Log();
  EXPECT_NE(launch.Log().find("e-stop cleared: episode " + std::to_string(paused.first) +
                              " resumes at frame " + std::to_string(paused.second)),
            std::string::npos)
      << launch.Log();
  ASSERT_TRUE(obs.collector.WaitComplete(5, 3, dds::In(90s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
}

// Nobody reads brids/pose in a lockstep run (the agents decide on the poses a frame carries),
// so the simulator writes none. A reader that joins mid-run, here while an e-stop holds
// the lockstep, gets the poses of every frame from its first on: the ones each frame
// carries. Domain 111.
TEST(Lockstep, APoseReaderJoiningMidRunGetsEveryFramesPoses) {
  const auto dir = TestDir("pose_reader_joins");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(111, {"episode.iterations=200", "episode.episodes=3"});
  Observer obs(config, overrides);
  auto frames = DeepFrames(obs, 5000);
  Console console(obs.participant);
  Process launch(LaunchArgv(config, overrides), dir / "launch.log", dir);
  std::map<FrameId, wire::Frame> framed;
  const auto take_frames = [&] {
    for (const auto& s : frames.Take()) {
      if (s.info.valid) framed[{s.data.episode, s.data.number}] = s.data;
    }
  };
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        take_frames();
        return !framed.empty() && framed.rbegin()->first > FrameId{1, 20};
      },
      dds::In(60s), 2ms))
      << launch.Log();
  ASSERT_TRUE(console.Engage("pose reader test")) << "the simulator's e-stop reader";
  ASSERT_TRUE(launch.WaitForLog("paused at frame", dds::In(20s))) << launch.Log();

  dds::QosOptions deep;
  deep.history_depth = 5000;
  dds::Reader<wire::Pose> poses(obs.participant, dds::kPoseTopic, deep);
  ASSERT_TRUE(
      dds::internal::PollUntil([&] { return poses.Matched().current == 1; }, dds::In(10s), 2ms))
      << "the simulator's pose writer";
  ASSERT_TRUE(console.Clear()) << "the simulator's operator reader";
  std::map<FrameId, std::map<std::int32_t, wire::Pose>> posed;  // by entity id
  const auto take_poses = [&] {
    for (const auto& s : poses.Take()) {
      if (s.info.valid) posed[{s.data.episode, s.data.frame}][s.data.entity_id] = s.data;
    }
  };
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        take_frames();
        take_poses();
        obs.collector.Poll();
        return obs.collector.collected().Complete(3, 3);
      },
      dds::In(90s), 2ms))
      << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  take_frames();
  take_poses();
  ASSERT_FALSE(posed.empty()) << "no pose came after the reader joined";
  const FrameId first = posed.begin()->first;
  std::size_t checked = 0;
  for (auto it = framed.lower_bound(first); it != framed.end(); ++it) {
    const auto got = posed.find(it->first);
    ASSERT_NE(got, posed.end()) << "no poses of frame " << it->first.second << " of episode "
                                << it->first.first << " (the reader's first: " << first.second
                                << " of " << first.first << ")";
    std::map<std::int32_t, wire::Pose> carried;
    for (const wire::Pose& p : dds::CarriedPoses(it->second)) carried[p.entity_id] = p;
    EXPECT_EQ(got->second, carried)
        << "frame " << it->first.second << " of episode " << it->first.first;
    ++checked;
  }
  // The reader joined during episode 1 and the run had 3 x 200 frames more or less after it.
  EXPECT_GE(checked, 200u) << "first pose at frame " << first.second << " of episode "
                           << first.first;
}

// The shipped two-machine config, as two launcher invocations on this machine with loopback
// addresses substituted for the machines'.
TEST(Lockstep, TwoMachineConfigAsTwoLaunchers) {
  const auto dir = TestDir("two_machine");
  const auto config = kConfigs / "two_machine_sim.pbtxt";
  const auto overrides = Overrides(
      103, {"episode.iterations=200", "episode.episodes=3", "runtime.network.interface=127.0.0.1",
            "runtime.network.peers=\"127.0.0.1\""});
  Observer obs(config, overrides);
  ASSERT_EQ(obs.cfg.config.runtime().network().profile(), config::Network::MULTI_MACHINE);
  Process machine_a(LaunchArgv(config, overrides, "simulator,coordinator"), dir / "a.log", dir);
  Process machine_b(LaunchArgv(config, overrides, "agent"), dir / "b.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(3, 3, dds::In(90s))) << machine_a.Log() << machine_b.Log();
  EXPECT_EQ(ExitCode(machine_a.Wait(dds::In(30s))), 0) << machine_a.Log();
  EXPECT_EQ(machine_b.Stop(dds::In(20s)), 128 + SIGTERM) << machine_b.Log();
  for (int id = 1; id <= 3; ++id) {
    EXPECT_NE(machine_b.Log().find("[agent:" + std::to_string(id) + "]"), std::string::npos);
  }
  EXPECT_EQ(machine_a.Log().find("[agent:"), std::string::npos);
  EXPECT_EQ(machine_b.Log().find("[simulator]"), std::string::npos);
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
}

// Bad samples written from this process: each is rejected with a logged reason naming the
// sender, counted, never applied; the run's numbers are those of the in-process run.
TEST(Lockstep, BadInputIsRejectedAndTheRunIsUnchanged) {
  const auto dir = TestDir("bad_input");
  const auto config = kConfigs / "sim_local.pbtxt";
  const auto overrides = Overrides(105, {"episode.iterations=200", "episode.episodes=3"});
  Observer obs(config, overrides);
  dds::Writer<wire::Action> actions(obs.participant, dds::kActionTopic);
  dds::Writer<wire::QTable> tables(obs.participant, dds::kQTableTopic);
  dds::Writer<wire::Frame> frames(obs.participant, dds::kFrameTopic);

  // The simulator alone first: the bad actions reach it before any agent owns an instance.
  Process sim(LaunchArgv(config, overrides, "simulator"), dir / "sim.log", dir);
  ASSERT_TRUE(actions.WaitForReaders(1, dds::In(30s))) << sim.Log();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  actions.Write({.agent_id = 7, .episode = 1, .frame = 0, .action_index = 0});
  actions.Write({.agent_id = 2, .episode = 1, .frame = 0, .action_index = 42});
  actions.Write({.agent_id = 3, .episode = 1, .frame = 0, .action_index = 1, .target_x_mm = nan});
  ASSERT_TRUE(sim.WaitForLog("rejected action from agent 7", dds::In(20s))) << sim.Log();
  ASSERT_TRUE(sim.WaitForLog("action index 42 out of range", dds::In(20s))) << sim.Log();
  ASSERT_TRUE(sim.WaitForLog("rejected action from agent 3", dds::In(20s))) << sim.Log();
  const std::string sim_log = sim.Log();
  EXPECT_NE(sim_log.find("agent id not in this deployment"), std::string::npos) << sim_log;
  EXPECT_NE(sim_log.find("rejected action from agent 2"), std::string::npos) << sim_log;
  EXPECT_NE(sim_log.find("non-finite target"), std::string::npos) << sim_log;
  EXPECT_NE(sim_log.find("[3 rejected]"), std::string::npos) << sim_log;

  // A process with id 2 first, then the deployment's agents 1..3: the launcher's agent 2
  // finds it, logs it and stops (its restarts too, until the launcher gives up on it).
  auto dup_argv = NodeArgv("brids_agent", config, overrides);
  dup_argv.insert(dup_argv.end(), {"--agent-id", "2", "--node-name", "agent-2-dup"});
  Process dup(dup_argv, dir / "dup.log", dir);
  // It has announced its id once it says ready; only then start the deployment's agents (a
  // loaded machine may otherwise bring the launcher's agent 2 up first).
  ASSERT_TRUE(dup.WaitForLog("agent 2 ready", dds::In(30s))) << dup.Log();
  Process agents(LaunchArgv(config, overrides, "agent"), dir / "agents.log", dir);
  ASSERT_TRUE(agents.WaitForLog("agent:2: given up", dds::In(60s))) << agents.Log();
  for (int id : {1, 3}) {  // agent 2 may stop before it says ready
    ASSERT_TRUE(agents.WaitForLog("agent " + std::to_string(id) + " ready", dds::In(30s)))
        << agents.Log();
  }
  EXPECT_GE(Count(agents.Log(), "duplicate agent id 2: another process"), 4u) << agents.Log();
  EXPECT_GE(Count(agents.Log(), "it was first, this process stops"), 4u) << agents.Log();
  ASSERT_TRUE(frames.WaitForReaders(3, dds::In(30s)));

  // Before the coordinator starts: frames of an episode that never runs (99) from a writer that
  // is not the simulator, one carrying a NaN pose of an entity nobody has, one whose poses do
  // not match it; a Q-table of the wrong shape for episode 1 and one for an episode not begun.
  // Q-tables are latched: the coordinator gets them on matching this process's writer, and
  // takes them while it collects episode 1, before any agent's table of it (a lockstep
  // episode of 200 frames is over in ~0.1 s: written during it, they could land in episode 2).
  wire::Frame stray{.episode = 99, .number = 10};
  dds::CarryPoses(stray, {{.entity_id = 42, .x_mm = nan, .y_mm = 1.0, .episode = 99, .frame = 10}});
  frames.Write(stray);
  wire::Frame short_of_poses{.episode = 99, .number = 11};
  dds::CarryPoses(short_of_poses, {{.entity_id = 1, .x_mm = 5, .y_mm = 5}});
  short_of_poses.entity_count = 2;
  frames.Write(short_of_poses);
  wire::QTable bad;
  bad.agent_id = 1;
  bad.episode = 1;
  bad.n_states = 3;
  bad.n_actions = 8;
  bad.values.assign(24, 1.0);
  bad.visits.assign(24, 0);
  tables.Write(bad);
  wire::QTable future = bad;  // an episode not yet begun
  future.agent_id = 3;
  future.episode = 99;
  tables.Write(future);
  Process coordinator(LaunchArgv(config, overrides, "coordinator"), dir / "coordinator.log", dir);

  ASSERT_TRUE(obs.collector.WaitComplete(3, 3, dds::In(90s))) << coordinator.Log();
  EXPECT_EQ(ExitCode(coordinator.Wait(dds::In(30s))), 0) << coordinator.Log();
  EXPECT_TRUE(coordinator.WaitForLog("rejected Q-table from agent 1", dds::In(5s)))
      << coordinator.Log();
  EXPECT_TRUE(coordinator.WaitForLog(
      "rejected Q-table from agent 3 for episode 99: episode 1 is being collected", dds::In(5s)))
      << coordinator.Log();
  EXPECT_TRUE(agents.WaitForLog("rejected pose of entity 42", dds::In(5s))) << agents.Log();
  EXPECT_NE(agents.Log().find("entity id not in this deployment (robots 1..3, the insect 0)"),
            std::string::npos)
      << agents.Log();
  EXPECT_TRUE(agents.WaitForLog("rejected frame 11 of episode 99 (publication 0x", dds::In(5s)))
      << agents.Log();
  EXPECT_NE(agents.Log().find("it carries 1 poses but says entity_count 2"), std::string::npos)
      << agents.Log();
  EXPECT_EQ(Count(agents.Log(), "duplicate agent id 1"), 0u);
  EXPECT_EQ(Count(agents.Log(), "duplicate agent id 3"), 0u);
  EXPECT_EQ(Count(sim.Log(), "rejected action"), 3u) << sim.Log();
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), config, overrides), "");
  EXPECT_EQ(agents.Stop(dds::In(20s)), 128 + SIGTERM);
  EXPECT_EQ(dup.Stop(dds::In(20s)), 0) << dup.Log();
  EXPECT_EQ(sim.Stop(dds::In(20s)), 128 + SIGTERM);
}

}  // namespace
}  // namespace brids::lockstep
