// A writer that is not an agent (issue 15 item 9): a lockstep run over real processes
// (brids_launch: simulator, 3 agents, coordinator) while an independent participant
// (action_intruder.c: plain C on the Cyclone C API, no project code) writes brids/action for
// agents 1..3 with ownership strength 1000, stays silent, then leaves mid-run. The run's
// numbers must equal the in-process run's exactly and the simulator must never drop an agent
// as gone. Domain ids 128..129.
#include <gtest/gtest.h>

#include <chrono>

#include "tests/integration/lockstep/lockstep_support.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;

TEST(Intruder, ForeignActionWriterNeitherStallsNorChangesTheRun) {
  const auto dir = TestDir("intruder");
  const auto config = kModeConfigs / "sim_local.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=128", "episode.iterations=300",
                                           "episode.episodes=40"};
  ModeObserver obs(config, overrides);
  Collector collector(obs.participant);
  Process launch(NodeArgv("brids_launch", config, overrides), dir / "launch.log", dir);
  // Silent for 1.5 s after writing (longer than the simulator's 1 s frame repeat), then it
  // leaves while the run goes on: 40 x 300 takes ~8 s on an idle 2-core machine (8 episodes
  // were over in 1.5 s there, so the intruder left after the run) and ~40 s at load 15.
  Process intruder(
      {(std::filesystem::path(BRIDS_BINARY_DIR) / "bin" / "brids_action_intruder").string(), "128",
       "1000", "1.5"},
      dir / "intruder.log", dir);
  ASSERT_TRUE(intruder.WaitForLog("intruder wrote episode", dds::In(60s)))
      << intruder.Log() << launch.Log();
  const auto wrote = dds::Clock::now();
  ASSERT_TRUE(intruder.WaitForLog("intruder left", dds::In(30s))) << intruder.Log();
  // It left mid-run (else this test would not test leaving): the last episode had not ended.
  EXPECT_EQ(Count(launch.Log(), "episode 40 ends"), 0u) << launch.Log();
  ASSERT_TRUE(collector.WaitComplete(40, 3, dds::In(200s))) << launch.Log();
  EXPECT_EQ(ExitCode(intruder.Wait(dds::In(30s))), 0) << intruder.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  std::printf("%s", intruder.Log().c_str());
  std::printf("run finished %.2f s after the intruder wrote\n",
              std::chrono::duration<double>(dds::Clock::now() - wrote).count());
  EXPECT_EQ(CompareWithInProcess(collector.collected(), config, overrides), "");
  const std::string log = launch.Log();
  for (const char* agent :
       {"agent 1", "agent 2", "agent 3"}) {  // the simulator's "agent n is gone"
    EXPECT_EQ(Count(log, std::string(agent) + " is gone"), 0u) << log;
  }
  EXPECT_EQ(Count(log, "still waiting for agents"), 0u) << log;
  // The intruder's samples were seen and refused, not missed: one line per writer.
  EXPECT_EQ(Count(log, "from a writer that is not agent"), 1u) << log;
}

}  // namespace
}  // namespace brids::lockstep
