// A writer that is not an agent (issue 15 item 9): a lockstep run over real processes
// (brids_launch: simulator, 3 agents, coordinator) while an independent participant
// (action_intruder.c: plain C on the Cyclone C API, no project code) writes brids/action for
// agents 1..3 with ownership strength 1000, stays silent, then leaves mid-run. The run's
// numbers must equal the in-process run's exactly and the simulator must never drop an agent
// as gone. Domain ids 128..129. And the coordinator's side: a participant writing agent-shaped
// statistics (unlabelled, as any participant can in an unsecured domain) neither stands in for
// a missing agent nor makes live agents gone when it leaves. Domain 162.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>

#include "idl/dds/topics.hpp"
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

// A participant that is not an agent writing agent-shaped statistics: announcements (episode
// 0, as an agent announces itself; transient-local, so a coordinator started later gets them).
// An agent counts only a writer labelled as its id as a duplicate of itself (agents/node), so an
// announcement made before the agents start does not make them stop.
struct StatsIntruder {
  explicit StatsIntruder(const dds::Domain& domain)
      : participant(std::in_place, domain, "stats-intruder"),
        writer(std::in_place, *participant, dds::kEpisodeStatsTopic) {}
  void Announce(const std::vector<std::int32_t>& ids) {
    for (std::int32_t id : ids) {
      wire::EpisodeStats hello;
      hello.agent_id = id;
      writer->Write(hello);
    }
  }
  void Leave() {
    writer.reset();
    participant.reset();
  }
  std::optional<dds::Participant> participant;
  std::optional<dds::Writer<wire::EpisodeStats>> writer;
};

// (a) Agent 3 is not there, the intruder announces it: the coordinator does not count it
// (before, three writers of statistics were three agents and the run started) and exits at
// runtime.start_timeout_s naming agent 3. (b) The intruder announces agents 1..3 before they
// start: each starts anyway (before, an agent took the announcement for a duplicate process
// with its id that was there first, and stopped); then the coordinator, and the intruder leaves
// during episode 1: no agent is "gone"
// (before, an intruder's announcement the coordinator saw before an agent's was taken as that
// agent's writer, and its leaving recorded the agent absent), every episode is recorded with
// all three and the numbers are the in-process run's. Domain 162.
TEST(Intruder, ForeignStatisticsWriterNeitherStandsInForAnAgentNorMakesOneGone) {
  const auto dir = TestDir("stats_intruder");
  const auto config = kModeConfigs / "sim_local.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=162", "episode.iterations=300",
                                           "episode.episodes=3", "runtime.start_timeout_s=5"};
  ModeObserver obs(config, overrides);
  {
    StatsIntruder intruder(obs.domain);
    intruder.Announce({3});
    Process others(
        NodeArgv("brids_launch", config, overrides, {"--only", "simulator,agent:1,agent:2"}),
        dir / "others_a.log", dir);
    ASSERT_TRUE(others.WaitForLog("agent 2 ready", dds::In(30s))) << others.Log();
    ASSERT_TRUE(others.WaitForLog("agent 1 ready", dds::In(30s))) << others.Log();
    Process coordinator(NodeArgv("brids_coordinator", config, overrides), dir / "coord_a.log", dir);
    EXPECT_EQ(ExitCode(coordinator.Wait(dds::In(30s))), 1) << coordinator.Log();
    const std::string log = coordinator.Log();
    EXPECT_NE(log.find("runtime.start_timeout_s (5.0 s): agent 3 is missing, so the coordinator "
                       "exits."),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("ignored statistics for agent 3 from a writer that is not agent 3's own"),
              std::string::npos)
        << log;
  }
  Collector collector(obs.participant);
  dds::Reader<wire::Frame> frames(obs.participant, dds::kFrameTopic);
  StatsIntruder intruder(obs.domain);
  intruder.Announce({1, 2, 3});
  Process others(
      NodeArgv("brids_launch", config, overrides, {"--only", "simulator,agent:1,agent:2,agent:3"}),
      dir / "others_b.log", dir);
  for (const char* ready : {"agent 1 ready", "agent 2 ready", "agent 3 ready"}) {
    ASSERT_TRUE(others.WaitForLog(ready, dds::In(30s))) << others.Log();
  }
  EXPECT_EQ(Count(others.Log(), "duplicate agent id"), 0u) << others.Log();
  Process coordinator(NodeArgv("brids_coordinator", config, overrides), dir / "coord_b.log", dir);
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (const auto& f : frames.Take()) {
          if (f.info.valid && f.data.episode == 1) return true;
        }
        return false;
      },
      dds::In(60s), 2ms))
      << coordinator.Log();
  intruder.Leave();  // during episode 1
  ASSERT_TRUE(collector.WaitComplete(3, 3, dds::In(120s))) << coordinator.Log();
  EXPECT_EQ(ExitCode(coordinator.Wait(dds::In(30s))), 0) << coordinator.Log();
  const std::string log = coordinator.Log();
  EXPECT_EQ(Count(log, "is gone (its statistics writer"), 0u) << log;
  EXPECT_EQ(Count(log, "is recorded without agent"), 0u) << log;
  // The intruder's announcements are older than the agents' own here, so a keep-last reader may
  // never show them to the coordinator; when it does, they are logged once (one writer).
  EXPECT_LE(Count(log, "from a writer that is not agent"), 1u) << log;
  EXPECT_EQ(CompareWithInProcess(collector.collected(), config, overrides), "");
}

}  // namespace
}  // namespace brids::lockstep
