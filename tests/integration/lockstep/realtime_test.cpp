// Real-time mode over real processes (brids_launch: the free-running simulator, 3 agents and
// the coordinator, runtime.mode = REAL_TIME), driven by operator commands written from this
// process through the typed DDS layer: the coordinator waits for START_EPISODE, frames and
// decisions advance on the clocks, ABORT_EPISODE ends the attempt with brids/episode ABORT
// and discards it (no record, the agents' tables back to the episode's start, the next START
// runs the same episode again), and completed episodes are recorded as in lockstep.
// Domain ids 65..69.
#include <gtest/gtest.h>

#include <chrono>
#include <numeric>

#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;

struct Bus {
  explicit Bus(const dds::Participant& p)
      : control(p, dds::kEpisodeTopic),
        frames(p, dds::kFrameTopic),
        actions(p, dds::kActionTopic),
        stats(p, dds::kEpisodeStatsTopic),
        tables(p, dds::kQTableTopic),
        op(p, dds::kOperatorTopic),
        collector(p) {}
  void Poll() {
    for (auto& s : control.Take()) {
      if (s.info.valid) controls.push_back(s.data);
    }
    for (auto& s : frames.Take()) {
      if (s.info.valid) frame_log.push_back(s.data);
    }
    for (auto& s : actions.Take()) {
      if (s.info.valid) action_log[s.data.agent_id].push_back({s.data, s.info.source_timestamp_ns});
    }
    for (auto& s : stats.Take()) {
      if (s.info.valid && s.data.episode > 0) stats_of[{s.data.agent_id, s.data.episode}] = s.data;
    }
    for (auto& s : tables.Take()) {
      if (s.info.valid) tables_of[{s.data.agent_id, s.data.episode}] = s.data;
    }
    collector.Poll();
  }
  std::size_t CountControls(wire::EpisodePhase phase, std::uint32_t episode) const {
    return static_cast<std::size_t>(std::count_if(
        controls.begin(), controls.end(),
        [&](const wire::EpisodeControl& c) { return c.phase == phase && c.episode == episode; }));
  }
  void Command(wire::OperatorCommandKind kind) { op.Write({.command = kind, .source_id = 42}); }

  dds::Reader<wire::EpisodeControl> control;
  dds::Reader<wire::Frame> frames;
  dds::Reader<wire::Action> actions;
  dds::Reader<wire::EpisodeStats> stats;
  dds::Reader<wire::QTable> tables;
  dds::Writer<wire::OperatorCommand> op;
  Collector collector;
  std::vector<wire::EpisodeControl> controls;
  std::vector<wire::Frame> frame_log;
  std::map<std::int32_t, std::vector<std::pair<wire::Action, std::int64_t>>> action_log;
  std::map<std::pair<std::int32_t, std::uint32_t>, wire::EpisodeStats> stats_of;
  std::map<std::pair<std::int32_t, std::uint32_t>, wire::QTable> tables_of;
};

TEST(RealTime, OperatorStartsAndAbortsEpisodesOnTheClock) {
  const auto dir = TestDir("real_time");
  const auto config = kModeConfigs / "sim_realtime.pbtxt";
  // Episodes end at the 40-frame cap (truncated): 4 s at 0.1 s a frame.
  const std::vector<std::string> overrides{"runtime.domain_id=65", "episode.episodes=2",
                                           "episode.iterations=40", "runtime.episode_timeout_s=0",
                                           "run.out_dir=out/rt"};
  ModeObserver obs(config, overrides);
  const double decision_s = obs.cfg.config.runtime().decision_period_s();
  Bus bus(obs.participant);
  Process launch(NodeArgv("brids_launch", config, overrides), dir / "launch.log", dir);
  const std::string waiting = "episode 1: waiting for the operator";
  ASSERT_TRUE(launch.WaitForLog(waiting, dds::In(60s))) << launch.Log();
  ASSERT_TRUE(bus.op.WaitForReaders(2, dds::In(20s))) << launch.Log();  // coordinator, simulator
  bus.Poll();
  EXPECT_EQ(bus.CountControls(wire::EpisodePhase::kStart, 1), 0u) << "started without operator";
  EXPECT_TRUE(bus.frame_log.empty());

  // Attempt 1: the operator starts it; frames and every agent's decisions advance; abort.
  bus.Command(wire::OperatorCommandKind::kStartEpisode);
  ASSERT_TRUE(PollUntil(
      bus,
      [&] {
        std::size_t acting = 0;
        for (const auto& [id, log] : bus.action_log) acting += log.size() >= 3 ? 1 : 0;
        return acting == 3 && !bus.frame_log.empty() && bus.frame_log.back().number >= 6;
      },
      30s))
      << launch.Log();
  EXPECT_EQ(bus.CountControls(wire::EpisodePhase::kStart, 1), 1u);
  bus.Command(wire::OperatorCommandKind::kAbortEpisode);
  ASSERT_TRUE(PollUntil(
      bus, [&] { return bus.CountControls(wire::EpisodePhase::kAbort, 1) == 1; }, 20s))
      << launch.Log();
  ASSERT_TRUE(dds::internal::PollUntil([&] { return Count(launch.Log(), waiting) == 2; },
                                       dds::In(20s), 10ms))
      << launch.Log();
  ASSERT_TRUE(launch.WaitForLog("episode 1 aborted at frame", dds::In(20s))) << launch.Log();
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] { return Count(launch.Log(), "episode 1 aborted: table back to its start") == 3; },
      dds::In(20s), 10ms))
      << launch.Log();
  bus.Poll();
  EXPECT_TRUE(bus.collector.collected().records.empty()) << "the aborted attempt was recorded";
  EXPECT_TRUE(bus.stats_of.empty()) << "the aborted attempt's statistics were published";
  const std::uint32_t aborted_at = bus.frame_log.back().number;
  EXPECT_LT(aborted_at, 40u);
  bus.frame_log.clear();
  bus.action_log.clear();

  // Attempt 2 of episode 1 (the same START again), then episode 2: both run to the cap.
  bus.Command(wire::OperatorCommandKind::kStartEpisode);
  ASSERT_TRUE(PollUntil(
      bus, [&] { return bus.collector.collected().records.count(1) != 0; }, 60s))
      << launch.Log();
  EXPECT_EQ(bus.CountControls(wire::EpisodePhase::kStart, 1), 2u);
  ASSERT_FALSE(bus.frame_log.empty());
  EXPECT_LT(bus.frame_log.front().number, 6u) << "a frame of the aborted attempt after it";
  for (std::size_t k = 1; k < bus.frame_log.size(); ++k) {
    ASSERT_GT(bus.frame_log[k].number, bus.frame_log[k - 1].number);
  }
  EXPECT_TRUE(bus.frame_log.back().truncated);
  EXPECT_EQ(bus.frame_log.back().number, 40u);
  ASSERT_TRUE(launch.WaitForLog("episode 2: waiting for the operator", dds::In(30s)))
      << launch.Log();
  bus.Command(wire::OperatorCommandKind::kStartEpisode);
  ASSERT_TRUE(bus.collector.WaitComplete(2, 3, dds::In(60s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  bus.Poll();

  const auto& records = bus.collector.collected().records;
  for (std::uint32_t e = 1; e <= 2; ++e) {
    EXPECT_EQ(records.at(e).iterations, 40u) << "episode " << e;
    EXPECT_EQ(records.at(e).scores.size(), 3u) << "episode " << e;
  }
  for (std::int32_t id = 1; id <= 3; ++id) {
    // Episode 1's table holds the retry's updates only: one visit per scored step.
    const wire::EpisodeStats& st = bus.stats_of.at({id, 1});
    const wire::QTable& t = bus.tables_of.at({id, 1});
    const auto visits = std::accumulate(t.visits.begin(), t.visits.end(), std::uint64_t{0});
    EXPECT_EQ(visits, st.iterations) << "agent " << id;
    EXPECT_GE(st.iterations, 3u) << "agent " << id;
    // Decisions on the agent's clock (not one per frame): mean spacing ~ decision period.
    const auto& log = bus.action_log.at(id);
    ASSERT_GE(log.size(), 3u);
    const double spacing_s =
        static_cast<double>(log.back().second - log.front().second) * 1e-9 / (log.size() - 1);
    EXPECT_GE(spacing_s, 0.8 * decision_s) << "agent " << id;
    for (std::size_t k = 1; k < log.size(); ++k) {
      if (log[k].first.episode == log[k - 1].first.episode) {
        EXPECT_GE(log[k].first.frame, log[k - 1].first.frame) << "agent " << id;
      }
    }
  }
  const std::string out = launch.Log();
  EXPECT_NE(out.find("1 aborted attempt(s) discarded and run again"), std::string::npos) << out;
  EXPECT_EQ(Count(out, "rejected"), 0u) << out;
  for (int id = 1; id <= 3; ++id) {
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "rt" /
                                        ("policy_agent" + std::to_string(id) + ".pb")));
  }
}

}  // namespace
}  // namespace brids::lockstep
