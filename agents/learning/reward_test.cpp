#include "agents/learning/reward.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace brids::agents {
namespace {

const Vec2 kGoal{1500, 1000};

TEST(RewardInputs, StraightTowardTheGoalIsFrontAndPositive) {
  const Vec2 before{1500, 400};
  const RewardInputs in = ComputeRewardInputs(before, {1500, 406}, kGoal);
  EXPECT_NEAR(in.delta_distance_mm, 6.0, 1e-9);
  EXPECT_NEAR(std::min(in.angle_deg, 360 - in.angle_deg), 0.0, 1e-9);
  EXPECT_NEAR(in.distance_mm, 594.0, 1e-9);
}

TEST(RewardInputs, AwayIsRearLeftAndRightAreCounterClockwise) {
  const Vec2 before{1500, 400};  // the goal is straight up (+y)
  EXPECT_NEAR(ComputeRewardInputs(before, {1500, 394}, kGoal).angle_deg, 180.0, 1e-9);
  EXPECT_NEAR(ComputeRewardInputs(before, {1500, 394}, kGoal).delta_distance_mm, -6.0, 1e-9);
  EXPECT_NEAR(ComputeRewardInputs(before, {1494, 400}, kGoal).angle_deg, 90.0, 1e-9);  // left
  EXPECT_NEAR(ComputeRewardInputs(before, {1506, 400}, kGoal).angle_deg, 270.0, 1e-9);  // right
}

TEST(RewardInputs, NoMoveCountsAsRear) {
  const RewardInputs in = ComputeRewardInputs({100, 100}, {100, 100}, kGoal);
  EXPECT_EQ(in.delta_distance_mm, 0.0);
  EXPECT_EQ(in.angle_deg, 180.0);
}

config::LoadedConfig WithReward(config::Reward::Kind kind) {
  config::LoadedConfig c;
  c.file = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt";
  c.config.mutable_learning()->mutable_reward()->set_kind(kind);
  return c;
}

TEST(Reward, NormalRewardIsClippedDistanceGain) {
  const auto r = MakeRewardFunction(WithReward(config::Reward::NORMAL));
  EXPECT_DOUBLE_EQ((*r)({3.0, 0, 500}), 0.5);
  EXPECT_DOUBLE_EQ((*r)({-60.0, 0, 500}), -1.0);
  EXPECT_DOUBLE_EQ((*r)({60.0, 0, 500}), 1.0);
}

TEST(Reward, FuzzyRewardPrefersProgressTowardTheGoal) {
  for (auto engine : {config::Reward::FUZZYLITE, config::Reward::COMPILED}) {
    config::LoadedConfig c = WithReward(config::Reward::FUZZY);
    c.config.mutable_learning()->mutable_reward()->set_engine(engine);
    const auto r = MakeRewardFunction(c);
    const double toward = (*r)(ComputeRewardInputs({1500, 400}, {1500, 406}, kGoal));
    const double away = (*r)(ComputeRewardInputs({1500, 400}, {1500, 394}, kGoal));
    const double sideways = (*r)(ComputeRewardInputs({1500, 400}, {1494, 400}, kGoal));
    EXPECT_GT(toward, 0.0);
    EXPECT_LT(away, 0.0);
    EXPECT_GT(toward, sideways);
    EXPECT_GT(sideways, away);
    const auto copy = r->Clone();
    EXPECT_EQ((*copy)(ComputeRewardInputs({1500, 400}, {1500, 406}, kGoal)), toward);
  }
}

TEST(Reward, MissingFisFileNamesTheFile) {
  config::LoadedConfig c = WithReward(config::Reward::FUZZY);
  c.config.mutable_learning()->mutable_reward()->set_fis_file("no_such_reward.fis");
  try {
    MakeRewardFunction(c);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_reward.fis"), std::string::npos) << e.what();
  }
}

TEST(Credit, TeamCreditsEveryoneGatedOnlyNearRobots) {
  config::Config c;
  c.mutable_world()->mutable_insect()->set_reaction_radius_mm(100);
  c.mutable_learning()->mutable_reward()->set_credit(config::Reward::TEAM);
  EXPECT_TRUE(EarnsCredit(c, {0, 0}, {1000, 1000}));
  c.mutable_learning()->mutable_reward()->set_credit(config::Reward::PROXIMITY_GATED);
  EXPECT_FALSE(EarnsCredit(c, {0, 0}, {1000, 1000}));
  EXPECT_TRUE(EarnsCredit(c, {1000, 1100}, {1000, 1000}));
  EXPECT_FALSE(EarnsCredit(c, {1000, 1100.01}, {1000, 1000}));
  c.mutable_learning()->mutable_reward()->set_credit_radius_mm(200);
  EXPECT_TRUE(EarnsCredit(c, {1000, 1150}, {1000, 1000}));
}

}  // namespace
}  // namespace brids::agents
