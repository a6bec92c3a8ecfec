// Per-host partial sums (sharing.partial_sums) over real processes: 6 learners hosted 3 per
// process, each process sending one brids/qtable_partial instead of 3 tables. The merged table
// of episode 1 equals the per-table merge of the same 6 tables (the in-process run's) within
// the documented bound (N + 2) * DBL_EPSILON * max_i |Q_i(s,a)| per cell, with weights and
// records exactly the in-process ones; a host killed mid-episode is its 3 learners absent and
// the run goes on (never waits beyond runtime.collect_timeout_s); a partial sum from a writer
// that is not its sources' host is ignored. Loopback, domain ids 5..8.
#include <gtest/gtest.h>
#include <signal.h>

#include <cfloat>

#include "coordinator/merge.hpp"
#include "deploy/runner/episode_runner.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";

// sim_local on 'domain', 6 agents, 'strategy' with partial sums, results in 'out'; launched:
// the simulator, the coordinator and 'agent_entries' (launch entries, e.g. agent_ids "1-3").
std::vector<std::string> RunOf(int domain, const std::string& strategy, int iterations,
                               int episodes, const fs::path& out,
                               const std::string& agent_entries) {
  return {"runtime.domain_id=" + std::to_string(domain),
          "episode.agents=6",
          "episode.iterations=" + std::to_string(iterations),
          "episode.episodes=" + std::to_string(episodes),
          "sharing.strategy=" + strategy,
          "sharing.partial_sums=true",
          "run.out_dir=\"" + out.string() + "\"",
          "runtime.launch.node={kind: \"simulator\" essential: true}," + agent_entries +
              ",{kind: \"coordinator\" essential: true exit_ends_run: true}"};
}

class PartialSumsMerge : public ::testing::TestWithParam<std::pair<std::string, int>> {};

TEST_P(PartialSumsMerge, TwoHostsMergeWithinTheBoundOfThePerTableMerge) {
  const auto& [strategy, domain] = GetParam();
  const auto dir = TestDir("partial_sums_" + strategy);
  const auto overrides =
      RunOf(domain, strategy, 150, 2, dir / "out",
            R"({kind: "agent" agent_ids: "1-3"},{kind: "agent" agent_ids: "4-6"})");
  ModeObserver obs(kConfig, overrides);
  Collector collector(obs.participant);
  // What the coordinator receives: per-learner tables (none after episode 0 expected) and the
  // hosts' partial sums.
  dds::Reader<wire::QTable> tables(obs.participant, dds::kQTableTopic, ObserverQos(1000));
  dds::Reader<wire::PartialQTable> partials(obs.participant, dds::kPartialQTableTopic,
                                            ObserverQos(1000));
  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);
  ASSERT_TRUE(collector.WaitComplete(2, 6, dds::In(120s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  EXPECT_EQ(Count(launch.Log(), "one partial sum of these 3 learners' tables"), 2u) << launch.Log();
  std::size_t episode_tables = 0;
  for (const auto& s : tables.Take()) episode_tables += s.info.valid && s.data.episode > 0;
  EXPECT_EQ(episode_tables, 0u) << "a learner sent its own table";
  std::set<std::vector<std::int32_t>> sources_of_episode_1;
  for (const auto& s : partials.Take()) {
    if (s.info.valid && s.data.episode == 1) sources_of_episode_1.insert(s.data.source_ids);
  }
  EXPECT_EQ(sources_of_episode_1, (std::set<std::vector<std::int32_t>>{{1, 2, 3}, {4, 5, 6}}));

  // The reference: the same episode 1 in-process without sharing leaves each learner's table
  // as it was before the merge (learning within an episode does not depend on the strategy).
  auto reference = overrides;
  reference.push_back("episode.episodes=1");
  reference.push_back("sharing.strategy=none");
  const config::LoadedConfig cfg = config::LoadConfig(kConfig, reference);
  const deploy::RunResult before = deploy::InProcessRun(cfg).Run();
  ASSERT_EQ(before.final_tables.size(), 6u);
  std::vector<coordinator::Contribution> flat;
  for (std::uint32_t i = 0; i < 6; ++i) flat.push_back({i + 1, &before.final_tables[i], {}, 0.0});
  const coordinator::MergedTable want =
      coordinator::MakeMergeStrategy(strategy, config::Sharing{})->Merge(flat).front();

  const wire::MergedQTable& got = collector.collected().merged.at({1, 1});
  EXPECT_EQ(got.source_ids, (std::vector<std::int32_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(got.weights, want.weights);
  ASSERT_EQ(got.values.size(), static_cast<std::size_t>(want.values.size()));
  std::size_t unequal = 0;
  for (std::size_t k = 0; k < got.values.size(); ++k) {
    double max_q = 0.0;
    for (const auto& t : before.final_tables) {
      max_q = std::max(max_q, std::abs(t.values().data()[k]));
    }
    const double d = std::abs(got.values[k] - want.values.data()[k]);
    ASSERT_LE(d, (6 + 2) * DBL_EPSILON * max_q) << "cell " << k;
    unequal += d != 0.0;
  }
  std::printf("%s: %zu of %zu cells differ from the per-table merge (all within the bound)\n",
              strategy.c_str(), unequal, got.values.size());
  // Episode 1 itself (before any merge) is exactly the in-process one.
  const auto& r = collector.collected().records.at(1);
  const auto& e = before.episodes.at(0);
  EXPECT_EQ(r.mean_insect_goal_distance_mm, e.mean_goal_distance_mm);
  EXPECT_EQ(r.iterations, e.iterations);
  ASSERT_EQ(r.scores.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(r.scores[i].score, e.agents[i].score) << i;
    EXPECT_EQ(r.scores[i].weight, want.weights[i]) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Strategies, PartialSumsMerge,
                         ::testing::Values(std::pair<std::string, int>{"equal", 5},
                                           std::pair<std::string, int>{"visit_weighted", 6}),
                         [](const auto& p) { return p.param.first; });

// A host of 3 learners killed (SIGKILL) mid-episode: it sends no partial sum, its learners'
// writers go, so the coordinator records agents 4-6 absent from that episode (its process is
// gone) without waiting out the collection, merges the other host's partial sum alone, and
// the run goes on to its end with the 3 left.
TEST(PartialSums, AHostKilledMidEpisodeIsItsLearnersAbsentAndTheRunGoesOn) {
  const auto dir = TestDir("partial_sums_killed_host");
  auto overrides = RunOf(7, "equal", 300, 3, dir / "out", R"({kind: "agent" agent_ids: "1-3"})");
  overrides.push_back("runtime.rejoin_wait_s=1");
  ModeObserver obs(kConfig, overrides);
  Collector collector(obs.participant);
  dds::Reader<wire::Action> actions(obs.participant, dds::kActionTopic, ObserverQos(1000));
  Process host(NodeArgv("brids_agent", kConfig, overrides, {"--agent-ids", "4-6"}),
               dir / "host.log", dir);
  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);
  ASSERT_TRUE(WaitForAction(actions, 4, 1, 20, dds::In(90s))) << launch.Log() << host.Log();
  ASSERT_EQ(kill(host.pid(), SIGKILL), 0);
  const auto killed = dds::Clock::now();
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        collector.Poll();
        return collector.collected().records.size() >= 3;
      },
      dds::In(90s), 20ms))
      << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  const auto& r1 = collector.collected().records.at(1);
  EXPECT_EQ(r1.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  ASSERT_EQ(r1.absent_agent_ids, (std::vector<std::int32_t>{4, 5, 6}));
  for (const auto& why : r1.absent_reasons) {
    EXPECT_NE(why.find("its process is gone"), std::string::npos) << why;
  }
  // Not by waiting out runtime.collect_timeout_s: the gone learners were not waited for.
  EXPECT_EQ(Count(launch.Log(), "waited runtime.collect_timeout_s"), 0u) << launch.Log();
  const wire::MergedQTable& m = collector.collected().merged.at({1, 1});
  EXPECT_EQ(m.source_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(m.weights, std::vector<double>(3, 1.0 / 3.0));
  for (std::uint32_t e = 2; e <= 3; ++e) {
    EXPECT_EQ(collector.collected().records.at(e).absent_agent_ids,
              (std::vector<std::int32_t>{4, 5, 6}))
        << e;
  }
  EXPECT_LT(dds::Clock::now() - killed, 60s);  // (3 episodes of 300 frames take seconds)
}

}  // namespace
}  // namespace brids::lockstep

namespace brids::lockstep {
namespace {

// Only the host's writer, labelled for the partial's sources, counts for them: a partial sum
// of agents 1-3 from another participant (here, with values no learner has) is ignored and
// logged, and the merge is exactly the per-table one of the tables agents 1-3 send themselves
// (their process runs without partial sums; the coordinator with them).
TEST(PartialSums, APartialSumFromAnotherWriterIsIgnored) {
  const auto dir = TestDir("partial_sums_foreign");
  const std::vector<std::string> common{
      "runtime.domain_id=8",    "episode.agents=3",
      "episode.iterations=100", "episode.episodes=2",
      "sharing.strategy=equal", "run.out_dir=\"" + (dir / "out").string() + "\""};
  auto coordinator = common;
  coordinator.push_back("sharing.partial_sums=true");
  coordinator.push_back(
      "runtime.launch.node={kind: \"simulator\" essential: true},"
      "{kind: \"coordinator\" essential: true exit_ends_run: true}");
  auto learners = common;
  learners.push_back("sharing.partial_sums=false");
  ModeObserver obs(kConfig, coordinator);
  Collector collector(obs.participant);
  dds::Writer<wire::PartialQTable> forged(obs.participant, dds::kPartialQTableTopic);
  wire::PartialQTable p;
  p.first_source_id = 1;
  p.episode = 1;
  p.strategy = "equal";
  p.source_ids = {1, 2, 3};
  p.source_visits = {0, 0, 0};
  p.n_states = 640;
  p.n_actions = 8;
  p.values.assign(640 * 8, 3.0e6);
  forged.Write(p);
  Process host(NodeArgv("brids_agent", kConfig, learners, {"--agent-ids", "1-3"}), dir / "host.log",
               dir);
  Process launch(NodeArgv("brids_launch", kConfig, coordinator), dir / "launch.log", dir);
  ASSERT_TRUE(collector.WaitComplete(2, 3, dds::In(120s))) << launch.Log() << host.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  EXPECT_EQ(Count(launch.Log(), "ignored a partial sum for agent 1 from a writer that is not"), 1u)
      << launch.Log();
  const auto& merged = collector.collected().merged.at({1, 1}).values;
  ASSERT_FALSE(merged.empty());
  EXPECT_LT(*std::max_element(merged.begin(), merged.end()), 1.0e6);
  EXPECT_EQ(CompareWithInProcess(collector.collected(), kConfig, common), "");
}

}  // namespace
}  // namespace brids::lockstep
