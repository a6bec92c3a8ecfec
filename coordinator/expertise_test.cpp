#include "coordinator/expertise.hpp"

#include <gtest/gtest.h>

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
