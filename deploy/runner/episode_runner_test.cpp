#include "deploy/runner/episode_runner.hpp"

#include <gtest/gtest.h>

namespace brids::deploy {
namespace {

config::LoadedConfig Shipped(const std::vector<std::string>& overrides = {}) {
  return config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt",
                            overrides);
}

TEST(InProcessRun, SameSeedGivesIdenticalRuns) {
  const auto cfg = Shipped({"episode.episodes=2", "episode.iterations=200"});
  InProcessRun a(cfg);
  InProcessRun b(cfg);
  std::vector<Vec2> traj_a;
  std::vector<Vec2> traj_b;
  const RunResult ra = a.Run([&](const FrameSample& f) { traj_a.push_back(f.world.insect.position); });
  const RunResult rb = b.Run([&](const FrameSample& f) { traj_b.push_back(f.world.insect.position); });
  ASSERT_EQ(traj_a.size(), 400u);
  EXPECT_EQ(traj_a, traj_b);
  ASSERT_EQ(ra.episodes.size(), 2u);
  for (std::size_t e = 0; e < 2; ++e) {
    EXPECT_EQ(ra.episodes[e].mean_goal_distance_mm, rb.episodes[e].mean_goal_distance_mm);
    EXPECT_EQ(ra.episodes[e].arrival_iteration, rb.episodes[e].arrival_iteration);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(ra.episodes[e].agents[i].score, rb.episodes[e].agents[i].score);
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ra.final_tables[i].values(), rb.final_tables[i].values());
  }
}

TEST(InProcessRun, DifferentSeedsGiveDifferentRuns) {
  InProcessRun a(Shipped({"episode.episodes=1", "episode.iterations=100", "run.seed=1"}));
  InProcessRun b(Shipped({"episode.episodes=1", "episode.iterations=100", "run.seed=2"}));
  EXPECT_NE(a.Run().episodes[0].mean_goal_distance_mm, b.Run().episodes[0].mean_goal_distance_mm);
}

TEST(InProcessRun, SharedStrategiesLeaveEveryLearnerWithTheSameTable) {
  for (const char* s : {"equal", "score_weighted", "visit_weighted"}) {
    InProcessRun run(Shipped({"episode.episodes=1", "episode.iterations=150",
                              std::string("sharing.strategy=") + s}));
    const RunResult r = run.Run();
    EXPECT_TRUE(r.episodes[0].shared);
    EXPECT_EQ(r.final_tables[0].values(), r.final_tables[1].values()) << s;
    EXPECT_EQ(r.final_tables[1].values(), r.final_tables[2].values()) << s;
    double weights = 0.0;
    for (const auto& a : r.episodes[0].agents) weights += a.weight;
    EXPECT_NEAR(weights, 1.0, 1e-9) << s;
  }
}

TEST(InProcessRun, NoSharingKeepsTablesApart) {
  InProcessRun run(Shipped({"episode.episodes=1", "episode.iterations=150",
                            "sharing.strategy=none"}));
  const RunResult r = run.Run();
  EXPECT_NE(r.final_tables[0].values(), r.final_tables[1].values());
}

TEST(InProcessRun, EndOnArrivalStopsTheEpisodeAndRecordsTheIteration) {
  // A huge arrival radius: the insect starts inside it and arrives at iteration 1.
  InProcessRun run(Shipped({"episode.episodes=1", "world.goal.arrival_radius_mm=5000",
                            "episode.end_on_arrival=true"}));
  const RunResult r = run.Run();
  ASSERT_TRUE(r.episodes[0].arrival_iteration.has_value());
  EXPECT_EQ(*r.episodes[0].arrival_iteration, 1u);
  EXPECT_EQ(r.episodes[0].iterations, 1u);
}

TEST(InProcessRun, ScoresAreFiniteAndInRange) {
  InProcessRun run(Shipped({"episode.episodes=2", "episode.iterations=200"}));
  for (const auto& e : run.Run().episodes) {
    for (const auto& a : e.agents) {
      EXPECT_GE(a.score, 0.0);
      EXPECT_LE(a.score, 1.0);
      EXPECT_GE(a.weight, 0.0);
      EXPECT_LE(a.weight, 1.0);
    }
  }
}

}  // namespace
}  // namespace brids::deploy
