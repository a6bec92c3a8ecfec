#include "coordinator/sharing_window.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "coordinator/coordinator.hpp"

namespace brids::coordinator {
namespace {

using agents::QTable;
using Values = QTable::Values;

QTable Table2x2(double q00, double q01, double q10, double q11) {
  QTable t(2, 2);
  t.SetValues((Values(2, 2) << q00, q01, q10, q11).finished());
  return t;
}

agents::EpisodeStats Rewards(std::initializer_list<double> rs) {
  agents::EpisodeStats s;
  for (double r : rs) s.Add(r);
  return s;
}

config::LoadedConfig Config(const std::string& strategy, std::uint32_t every,
                            std::uint32_t period = 1) {
  config::LoadedConfig cfg;
  cfg.file = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt";
  cfg.config.mutable_sharing()->set_strategy(strategy);
  cfg.config.mutable_sharing()->set_every_iterations(every);
  cfg.config.mutable_sharing()->set_period_episodes(period);
  return cfg;
}

TEST(SharingWindow, StatsSinceSubtractsSumsAndCounts) {
  // Episode so far: -0.5, 0.25, 0, 1; at the last merge: -0.5. The window: 0.25, 0, 1.
  const auto w = StatsSince(Rewards({-0.5, 0.25, 0.0, 1.0}), Rewards({-0.5}));
  EXPECT_EQ(w.iterations, 3u);
  EXPECT_DOUBLE_EQ(w.sum_reward, 1.25);
  EXPECT_DOUBLE_EQ(w.sum_abs_reward, 1.25);
  EXPECT_DOUBLE_EQ(w.sum_positive, 1.25);
  EXPECT_DOUBLE_EQ(w.sum_negative, 0.0);
  EXPECT_EQ(w.nonnegative, 3u);  // 0 counts as positive (eq. 3.2)
  EXPECT_DOUBLE_EQ(w.average_reward(), 1.25 / 3);
  EXPECT_DOUBLE_EQ(w.positive_fraction(), 1.0);
}

TEST(SharingWindow, ScheduleIsEveryKIterationsOfASharingEpisodeButItsLast) {
  const EpisodeCoordinator k2(Config("equal", 2));
  std::vector<std::uint32_t> due;
  for (std::uint32_t k = 1; k <= 5; ++k) {
    if (k2.SharesWithin(1, k, 5)) due.push_back(k);
  }
  EXPECT_EQ(due, (std::vector<std::uint32_t>{2, 4}));
  EXPECT_FALSE(k2.SharesWithin(1, 4, 4));  // the episode's last iteration: its own merge
  const EpisodeCoordinator once(Config("equal", 0));
  for (std::uint32_t k = 1; k <= 5; ++k) EXPECT_FALSE(once.SharesWithin(1, k, 5));
  const EpisodeCoordinator every_other_episode(Config("equal", 2, 2));
  EXPECT_FALSE(every_other_episode.SharesWithin(1, 2, 5));  // episode 1 does not share at all
  EXPECT_TRUE(every_other_episode.SharesWithin(2, 2, 5));
}

// Two agents, two states x two actions, K = 2, score-weighted sharing (eq. 3.4). Agent 1 earns
// -0.5, -0.5 in iterations 1-2 and +0.5, +0.5 in 3-4; agent 2 the opposite. Scored on the
// windows, agent 1 is the worse learner at the first merge and the better one at the second;
// scored on the episode so far (sum 0 for both after 4) they would weigh the same.
TEST(SharingWindow, HandWorkedTwoAgentsTwoStatesMergeAfterKIterations) {
  const config::LoadedConfig cfg = Config("score_weighted", 2);
  const EpisodeCoordinator coordinator(cfg);
  const ExpertiseScorer& scorer = coordinator.scorer();
  // Eqs. 3.1-3.3 by hand: window -0.5, -0.5: average -0.5, positive fraction 0, |average| 0.5.
  const double bad = scorer.Score(-0.5, 0.0, 0.5);
  const double good = scorer.Score(0.5, 1.0, 0.5);
  ASSERT_GT(good - bad, 0.1) << "the FIS must tell these windows apart for the test to mean much";

  SharingWindow window(2);
  window.Restart();
  // Merge after iteration 2: the window is the episode so far.
  const QTable a1 = Table2x2(1, 0, 0, 0);
  const QTable b1 = Table2x2(0, 0, 0, 2);
  ASSERT_TRUE(coordinator.SharesWithin(1, 2, 500));
  const auto first = coordinator.FinishEpisode(
      1, window.Close({{1, &a1, Rewards({-0.5, -0.5}), 0.0}, {2, &b1, Rewards({0.5, 0.5}), 0.0}}));
  ASSERT_EQ(first.merged.size(), 2u);
  EXPECT_DOUBLE_EQ(first.agents[0].score, bad);
  EXPECT_DOUBLE_EQ(first.agents[1].score, good);
  // Q = (bad * Q1 + good * Q2) / (bad + good): (0,0) from agent 1 only, (1,1) from agent 2.
  const Values after_first =
      (Values(2, 2) << bad / (bad + good), 0, 0, 2 * good / (bad + good)).finished();
  for (const auto& m : first.merged) EXPECT_TRUE(m.values.isApprox(after_first, 1e-12));

  // Merge after iteration 4: the learners' statistics of the episode so far (4 rewards each),
  // the window is iterations 3-4 only.
  const QTable a2 = Table2x2(2, 0, 0, 0);
  const QTable b2 = Table2x2(0, 0, 0, 4);
  ASSERT_TRUE(coordinator.SharesWithin(1, 4, 500));
  const auto second = coordinator.FinishEpisode(
      1, window.Close({{1, &a2, Rewards({-0.5, -0.5, 0.5, 0.5}), 0.0},
                       {2, &b2, Rewards({0.5, 0.5, -0.5, -0.5}), 0.0}}));
  EXPECT_EQ(second.agents[0].stats.iterations, 2u);
  EXPECT_DOUBLE_EQ(second.agents[0].stats.sum_reward, 1.0);
  EXPECT_DOUBLE_EQ(second.agents[1].stats.sum_negative, 1.0);
  EXPECT_DOUBLE_EQ(second.agents[0].score, good);
  EXPECT_DOUBLE_EQ(second.agents[1].score, bad);
  const Values after_second =
      (Values(2, 2) << 2 * good / (bad + good), 0, 0, 4 * bad / (bad + good)).finished();
  for (const auto& m : second.merged) EXPECT_TRUE(m.values.isApprox(after_second, 1e-12));
  // Not the episode-so-far weighting (equal scores: the plain mean 1, 2).
  EXPECT_GT(std::abs(second.merged[0].values(0, 0) - 1.0), 0.1);

  // A new episode starts with empty windows again.
  window.Restart();
  const auto fresh = window.Close({{1, &a2, Rewards({0.5}), 0.0}, {2, &b2, Rewards({0.5}), 0.0}});
  EXPECT_EQ(fresh[0].stats.iterations, 1u);
  EXPECT_THROW((void)window.Close({{1, &a2, Rewards({0.5}), 0.0}}), std::invalid_argument);
}

}  // namespace
}  // namespace brids::coordinator
