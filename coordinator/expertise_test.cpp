#include "coordinator/expertise.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "coordinator/coordinator.hpp"

namespace brids::coordinator {
namespace {

const std::string kFis = std::string(BRIDS_SOURCE_DIR) + "/deploy/fuzzy/expertise.fis";

TEST(Expertise, BetterStatisticsScoreHigher) {
  const ExpertiseScorer s(kFis);
  const double good = s.Score(0.8, 0.95, 0.8);
  const double bad = s.Score(-0.8, 0.05, 0.8);
  EXPECT_GT(good, bad);
  EXPECT_GE(bad, 0.0);
  EXPECT_LE(good, 1.0);
}

TEST(Expertise, ScoresFromEpisodeStatsUseEquations31To33) {
  const ExpertiseScorer s(kFis);
  agents::EpisodeStats st;
  for (double r : {0.5, -0.25, 0.0, 1.0}) st.Add(r);
  EXPECT_DOUBLE_EQ(s.Score(st), s.Score(1.25 / 4, 0.75, 1.75 / 4));
}

TEST(Expertise, NonFiniteInputIsAnError) {
  const ExpertiseScorer s(kFis);
  EXPECT_THROW((void)s.Score(std::nan(""), 0.5, 0.5), fuzzy::FuzzyError);
}

// Seeded inputs over the three ranges ([-1, 1], [0, 1], [0, 1]), a few outside them.
std::vector<std::array<double, 3>> SampleInputs(std::size_t n) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> avg(-1.1, 1.1);
  std::uniform_real_distribution<double> unit(-0.05, 1.05);
  std::vector<std::array<double, 3>> out(n);
  for (auto& x : out) x = {avg(rng), unit(rng), unit(rng)};
  return out;
}

TEST(Expertise, CompiledEngineGivesFuzzylitesScores) {
  const ExpertiseScorer lite(kFis, config::Reward::FUZZYLITE);
  const ExpertiseScorer compiled(kFis, config::Reward::COMPILED);
  double max_diff = 0.0;
  for (const auto& x : SampleInputs(2000)) {
    const double c = compiled.Score(x[0], x[1], x[2]);
    ASSERT_GE(c, 0.0);
    ASSERT_LE(c, 1.0);
    max_diff = std::max(max_diff, std::abs(c - lite.Score(x[0], x[1], x[2])));
  }
  // fuzzylite samples the centroid at 100 points; the compiled evaluator is exact.
  EXPECT_LT(max_diff, 1e-3);
  EXPECT_THROW((void)compiled.Score(0.1, std::nan(""), 0.5), fuzzy::FuzzyError);
}

TEST(Coordinator, ExpertiseEngineFromConfigIsTheOneScoring) {
  config::LoadedConfig cfg;
  cfg.file = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt";
  cfg.config.mutable_sharing()->set_expertise_engine(config::Reward::COMPILED);
  const EpisodeCoordinator c(cfg);
  const ExpertiseScorer compiled(kFis, config::Reward::COMPILED);
  const ExpertiseScorer lite(kFis, config::Reward::FUZZYLITE);
  std::size_t differs_from_fuzzylite = 0;
  for (const auto& x : SampleInputs(200)) {
    const double s = c.scorer().Score(x[0], x[1], x[2]);
    EXPECT_EQ(s, compiled.Score(x[0], x[1], x[2]));
    if (s != lite.Score(x[0], x[1], x[2])) ++differs_from_fuzzylite;
  }
  // The two engines round differently almost everywhere, so this tells them apart.
  EXPECT_GT(differs_from_fuzzylite, 100u);
}

TEST(Coordinator, UnknownStrategyInConfigNamesTheFileAndField) {
  config::LoadedConfig cfg;
  cfg.file = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt";
  cfg.config.mutable_sharing()->set_strategy("telepathy");
  try {
    EpisodeCoordinator c(cfg);
    FAIL();
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sim_local.pbtxt"), std::string::npos) << what;
    EXPECT_NE(what.find("sharing.strategy"), std::string::npos) << what;
    EXPECT_NE(what.find("telepathy"), std::string::npos) << what;
  }
}

TEST(Coordinator, SharingScheduleAndEpisodeSeeds) {
  config::LoadedConfig cfg;
  cfg.file = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt";
  cfg.config.mutable_sharing()->set_period_episodes(2);
  const EpisodeCoordinator c(cfg);
  EXPECT_FALSE(c.SharesAfter(1));
  EXPECT_TRUE(c.SharesAfter(2));
  EXPECT_NE(c.EpisodeSeed(1), c.EpisodeSeed(2));
  EXPECT_EQ(c.EpisodeSeed(3), EpisodeCoordinator(cfg).EpisodeSeed(3));
}

}  // namespace
}  // namespace brids::coordinator
