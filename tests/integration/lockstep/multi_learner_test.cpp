// Several learners per process (brids_agent --agent-ids, a launch entry's agent_ids), each its
// own DDS participant: a lockstep run with 6 agents hosted 3 per process gets exactly the
// in-process numbers; killing one such process mid-episode is 3 agents lost (the simulator
// steps without them, the coordinator records all 3 absent from that episode only), and the
// process the launcher restarts rejoins every one of them from its own checkpoint. Real
// processes on loopback, observed from this process as a DDS participant. Domain ids 167..169;
// domain 9: 100 learners, robot 100 a robot of its own since the insect is entity 0.
#include <gtest/gtest.h>
#include <signal.h>

#include <sstream>

#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";

// A run of sim_local on 'domain' with 6 agents in two processes, agents 1-3 and 4-6 (each
// restarted on failure), 'iterations' x 'episodes', run.out_dir 'out'.
std::vector<std::string> SixInTwo(int domain, int iterations, int episodes, const fs::path& out) {
  const std::string restart = " restart { mode: ON_FAILURE max_restarts: 3 }";
  return {"runtime.domain_id=" + std::to_string(domain),
          "episode.agents=6",
          "episode.iterations=" + std::to_string(iterations),
          "episode.episodes=" + std::to_string(episodes),
          "run.out_dir=\"" + out.string() + "\"",
          "runtime.launch.node={kind: \"simulator\" essential: true" + restart +
              "},{kind: \"agent\" agent_ids: \"1-3\"" + restart +
              "},{kind: \"agent\" agent_ids: " + "\"4-6\"" + restart +
              "},{kind: \"coordinator\" essential: true exit_ends_run: true" + restart + "}"};
}

TEST(MultiLearner, SixAgentsInTwoProcessesEqualTheInProcessRun) {
  const auto dir = TestDir("multi_learner_same_answer");
  const auto overrides = SixInTwo(167, 150, 3, dir / "out");
  const LaunchedRun run = RunLaunched(kConfig, overrides, dir, 3, 6, 120s);
  ASSERT_TRUE(run.complete) << run.log;
  EXPECT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(CompareWithInProcess(run.collected, kConfig, overrides), "");
  const std::string& log = run.log;
  // Two agent processes, each hosting its three learners as participants of their own.
  EXPECT_GT(StartedPid(log, "agent:1-3", 1), 0) << log;
  EXPECT_GT(StartedPid(log, "agent:4-6", 1), 0) << log;
  EXPECT_EQ(StartedPid(log, "agent:1", 1), 0) << log;
  EXPECT_EQ(Count(log, "hosting 3 learners"), 2u) << log;
  for (int id = 1; id <= 6; ++id) {
    // "[agent:1-3] <time> info [agent-2] agent 2 ready: ...": learner 2 in the first process.
    const std::string process = id <= 3 ? "[agent:1-3] " : "[agent:4-6] ";
    const std::string ready =
        "[agent-" + std::to_string(id) + "] agent " + std::to_string(id) + " ready";
    std::istringstream lines(log);
    std::size_t found = 0;
    for (std::string line; std::getline(lines, line);) {
      found += line.rfind(process, 0) == 0 && line.find(ready) != std::string::npos ? 1 : 0;
    }
    EXPECT_EQ(found, 1u) << "learner " << id << " in " << process << log;
  }
  for (const auto& [episode, r] : run.collected.records) {
    EXPECT_EQ(r.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3, 4, 5, 6})) << episode;
  }
  EXPECT_EQ(Count(log, "rejected"), 0u) << log;
}

TEST(MultiLearner, KillingAProcessOfThreeLearnersIsThreeAgentsLostAndAllRejoin) {
  const auto dir = TestDir("multi_learner_kill");
  const fs::path out = dir / "out";
  const auto overrides = SixInTwo(168, 200, 4, out);
  ModeObserver obs(kConfig, overrides);
  Collector collector(obs.participant);
  dds::Reader<wire::Action> actions(obs.participant, dds::kActionTopic, ObserverQos(64));
  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);
  // Mid-episode 2: agent 2 (of the process hosting 1-3) has acted on frame 50.
  ASSERT_TRUE(WaitForAction(actions, 2, 2, 50, dds::In(120s))) << launch.Log();
  const pid_t host = StartedPid(launch.Log(), "agent:1-3", 1);
  ASSERT_GT(host, 0) << launch.Log();
  ASSERT_EQ(::kill(host, SIGKILL), 0);

  ASSERT_TRUE(collector.WaitComplete(4, 6, dds::In(120s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  const std::string log = launch.Log();
  for (int id = 1; id <= 3; ++id) {
    const std::string agent = "agent " + std::to_string(id) + " is gone (its ";
    EXPECT_EQ(Count(log, agent + "action writer"), 1u) << log;      // the simulator
    EXPECT_EQ(Count(log, agent + "statistics writer"), 1u) << log;  // the coordinator
    const fs::path checkpoint = out / ("policy_agent" + std::to_string(id) + ".pb");
    EXPECT_EQ(Count(log, "resumed from checkpoint " + checkpoint.string()), 1u) << log;
  }
  for (int id = 4; id <= 6; ++id) {
    EXPECT_EQ(Count(log, "agent " + std::to_string(id) + " is gone"), 0u) << log;
  }
  EXPECT_GT(StartedPid(log, "agent:1-3", 2), 0) << "not restarted\n" << log;
  EXPECT_EQ(StartedPid(log, "agent:4-6", 2), 0) << log;
  // Episode 2 without the three, named; every other episode with all six.
  const auto& records = collector.collected().records;
  ASSERT_EQ(records.size(), 4u);
  for (const auto& [episode, r] : records) {
    const bool lost = episode == 2;
    EXPECT_EQ(r.absent_agent_ids,
              lost ? (std::vector<std::int32_t>{1, 2, 3}) : std::vector<std::int32_t>{})
        << "episode " << episode;
    EXPECT_EQ(r.live_agent_ids, lost ? (std::vector<std::int32_t>{4, 5, 6})
                                     : (std::vector<std::int32_t>{1, 2, 3, 4, 5, 6}))
        << "episode " << episode;
  }
  const auto& merged = collector.collected().merged;
  ASSERT_EQ(merged.count({4, 2}), 1u);
  EXPECT_EQ(merged.at({4, 2}).source_ids, (std::vector<std::int32_t>{4, 5, 6}));
  EXPECT_EQ(Count(log, "rejected"), 0u) << log;
}

// 100 learners, 25 per process: up to wire schema 7 robot 100's pose was the insect's
// instance (entity 100), learner 100 never saw its robot and every episode stalled at frame
// 0, so the loader refused more than 99. With the insect at entity 0 the run completes with
// every learner live and equals the in-process run. The arena and start ring of
// tests/bench/netns_bench.sh (the default ring holds ~50 e-pucks). Domain 9.
TEST(MultiLearner, HundredLearnersInFourProcessesEqualTheInProcessRun) {
  const auto dir = TestDir("multi_learner_hundred");
  std::string launch = "{kind: \"simulator\" essential: true}";
  for (int first = 1; first <= 100; first += 25) {
    launch += ",{kind: \"agent\" agent_ids: \"" + std::to_string(first) + "-" +
              std::to_string(first + 24) + "\"}";
  }
  launch += ",{kind: \"coordinator\" essential: true exit_ends_run: true}";
  const std::vector<std::string> overrides{
      "runtime.domain_id=9",
      "episode.agents=100",
      "episode.iterations=10",
      "episode.episodes=2",
      "run.out_dir=\"" + (dir / "out").string() + "\"",
      "world.arena.width_mm=4000",
      "world.arena.height_mm=4000",
      "world.start.insect.x_mm=1500",
      "world.start.insect.y_mm=2500",
      "world.start.robot_ring_max_mm=900",
      "runtime.launch.node=" + launch};
  const LaunchedRun run = RunLaunched(kConfig, overrides, dir, 2, 100, 240s);
  ASSERT_TRUE(run.complete) << run.log;
  EXPECT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(CompareWithInProcess(run.collected, kConfig, overrides), "");
  std::vector<std::int32_t> all(100);
  for (int i = 0; i < 100; ++i) all[static_cast<std::size_t>(i)] = i + 1;
  for (const auto& [episode, r] : run.collected.records) {
    EXPECT_EQ(r.live_agent_ids, all) << episode;
    EXPECT_TRUE(r.absent_agent_ids.empty()) << episode;
  }
  EXPECT_EQ(Count(run.log, "hosting 25 learners"), 4u) << run.log;
  EXPECT_EQ(Count(run.log, "still waiting for agents"), 0u) << run.log;
  EXPECT_EQ(Count(run.log, "rejected"), 0u) << run.log;
}

}  // namespace
}  // namespace brids::lockstep
