#include "agents/learning/learner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "simulator/kinematics/diff_drive.hpp"

namespace brids::agents {
namespace {

config::LoadedConfig NormalRewardConfig() {
  config::LoadedConfig c;
  c.config.mutable_learning()->mutable_reward()->set_kind(config::Reward::NORMAL);
  c.config.mutable_learning()->mutable_reward()->set_credit(config::Reward::TEAM);
  c.config.mutable_learning()->mutable_q()->set_alpha(0.5);
  c.config.mutable_learning()->mutable_q()->set_gamma(0.8);
  c.config.mutable_learning()->mutable_q()->set_epsilon(0.2);
  return c;
}

TEST(EpisodeStats, Equations31To33) {
  EpisodeStats s;
  for (double r : {0.5, -0.25, 0.0, 1.0}) s.Add(r);
  EXPECT_DOUBLE_EQ(s.average_reward(), 1.25 / 4);
  EXPECT_DOUBLE_EQ(s.positive_fraction(), 3.0 / 4);  // r >= 0 counts as positive
  EXPECT_DOUBLE_EQ(s.abs_average_reward(), 1.75 / 4);
  EXPECT_DOUBLE_EQ(s.sum_positive, 1.5);
  EXPECT_DOUBLE_EQ(s.sum_negative, 0.25);
  EXPECT_EQ(EpisodeStats{}.average_reward(), 0.0);
}

TEST(Learner, LockstepRefusesAStepLongerThanOneIterationsMove) {
  config::LoadedConfig cfg = NormalRewardConfig();
  cfg.file = "lab.pbtxt";
  const sim::DiffDriveParams robot = sim::DiffDriveParams::FromConfig(cfg.config.world().robot());
  const double max_move = robot.max_speed_mm_s() * cfg.config.world().iteration_period_s();
  cfg.config.mutable_learning()->mutable_actions()->set_step_mm(max_move);
  EXPECT_NO_THROW(Learner(cfg, 1));
  cfg.config.mutable_learning()->mutable_actions()->set_step_mm(max_move + 0.5);
  try {
    Learner l(cfg, 1);
    FAIL() << "a step the wheels cannot make in one iteration was accepted";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lab.pbtxt"), std::string::npos) << what;
    EXPECT_NE(what.find("learning.actions.step_mm"), std::string::npos) << what;
  }
  // In REAL_TIME an action is a target driven to over several frames: no limit per iteration.
  cfg.config.mutable_runtime()->set_mode(config::Runtime::REAL_TIME);
  EXPECT_NO_THROW(Learner(cfg, 1));
}

TEST(Learner, UpdatesThePreviousStateActionWithTheRewardOfTheInsectsMove) {
  const config::LoadedConfig cfg = NormalRewardConfig();
  Learner l(cfg, 1);
  l.BeginEpisode(1, 99);
  const Vec2 goal{1500, 1000};
  const Observation o0{{400, 500}, {500, 550}, goal};
  const Decision d0 = l.Act(o0);
  const std::uint32_t s0 = l.states().Encode(o0);
  // The insect moved 6 mm straight toward the goal: normal reward 6/6 = 1.
  const Vec2 dir = (goal - o0.insect).normalized();
  const Observation o1{d0.target, o0.insect + 6 * dir, goal};
  const std::uint32_t s1 = l.states().Encode(o1);
  const double max_next_before = l.table().MaxValue(s1);
  l.Act(o1);
  EXPECT_NEAR(l.last_reward(), 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(l.table().at(s0, d0.action), 0.5 * (1.0 + 0.8 * max_next_before));
  EXPECT_EQ(l.table().visits(s0, d0.action), 1u);
  EXPECT_EQ(l.stats().iterations, 1u);
}

TEST(Learner, ProximityGatedCreditGivesZeroToFarRobots) {
  config::LoadedConfig cfg = NormalRewardConfig();
  cfg.config.mutable_learning()->mutable_reward()->set_credit(config::Reward::PROXIMITY_GATED);
  Learner l(cfg, 2);
  l.BeginEpisode(1, 5);
  const Vec2 goal{1500, 1000};
  l.Act({{100, 100}, {800, 800}, goal});
  l.Act({{100, 100}, {806, 806}, goal});
  EXPECT_EQ(l.last_reward(), 0.0);
  EXPECT_EQ(l.stats().positive_fraction(), 1.0);
}

TEST(Learner, SameSeedSameDecisionsDifferentSeedDifferentDecisions) {
  const config::LoadedConfig cfg = NormalRewardConfig();
  auto run = [&](std::uint64_t seed) {
    Learner l(cfg, 3);
    l.BeginEpisode(1, seed);
    std::vector<std::uint32_t> actions;
    Observation o{{400, 500}, {500, 550}, {1500, 1000}};
    for (int k = 0; k < 200; ++k) {
      const Decision d = l.Act(o);
      actions.push_back(d.action);
      o.robot = d.target;
      o.insect += Vec2(std::cos(k * 0.1), std::sin(k * 0.1));
    }
    return actions;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

TEST(Learner, EpsilonDecaysPerEpisodeWithAFloor) {
  config::LoadedConfig cfg = NormalRewardConfig();
  cfg.config.mutable_learning()->mutable_q()->set_epsilon_decay(0.5);
  cfg.config.mutable_learning()->mutable_q()->set_epsilon_min(0.06);
  Learner l(cfg, 1);
  l.BeginEpisode(1, 1);
  EXPECT_DOUBLE_EQ(l.epsilon(), 0.2);
  l.BeginEpisode(2, 1);
  EXPECT_DOUBLE_EQ(l.epsilon(), 0.1);
  l.BeginEpisode(3, 1);
  EXPECT_DOUBLE_EQ(l.epsilon(), 0.06);
}

TEST(Learner, EvaluationModeNeitherExploresNorLearns) {
  const config::LoadedConfig cfg = NormalRewardConfig();
  Learner l(cfg, 1);
  l.SetEvaluationMode(true);
  l.BeginEpisode(1, 1);
  Observation o{{400, 500}, {500, 550}, {1500, 1000}};
  for (int k = 0; k < 50; ++k) {
    o.robot = l.Act(o).target;
    o.insect += Vec2(3, 1);
  }
  l.EndEpisode(o, false);
  EXPECT_EQ(l.table().visit_counts().sum(), 0u);
  EXPECT_EQ(l.table().values().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(l.stats().iterations, 50u);
}

config::LoadedConfig WithProfile(double bias_x, double bias_y, double noise, std::uint32_t fresh) {
  config::LoadedConfig c = NormalRewardConfig();
  auto* a = c.config.mutable_world()->add_agent();
  a->set_id(2);
  a->set_pose_bias_x_mm(bias_x);
  a->set_pose_bias_y_mm(bias_y);
  a->set_pose_noise_mm(noise);
  a->set_fresh_from_episode(fresh);
  return c;
}

TEST(LearnerProfile, BiasShiftsThePerceivedPoseByExactlyTheBias) {
  const config::LoadedConfig cfg = WithProfile(25.0, -40.0, 0.0, 0);
  Learner biased(cfg, 2);
  Learner nominal(cfg, 1);  // the profile is agent 2's only
  biased.BeginEpisode(1, 5);
  nominal.BeginEpisode(1, 5);
  const Observation o{{400, 500}, {500, 550}, {1500, 1000}};
  EXPECT_EQ(biased.Perceive(o).robot, o.robot + Vec2(25.0, -40.0));
  EXPECT_EQ(biased.Perceive(o).insect, o.insect);
  EXPECT_EQ(nominal.Perceive(o).robot, o.robot);
  // The state is that of the perceived pose; the move is the step from the true pose.
  const Decision d = biased.Act(o);
  const Observation seen{o.robot + Vec2(25.0, -40.0), o.insect, o.goal};
  EXPECT_NEAR((d.target - o.robot).norm(), biased.actions().step_mm(), 1e-9);
  EXPECT_EQ(d.target,
            biased.actions().Target(o.robot, d.action, biased.states().ReferenceAngle(seen)));
}

TEST(LearnerProfile, PoseNoiseHasTheConfiguredSigmaAndIsSeeded) {
  constexpr double kSigma = 30.0;
  const config::LoadedConfig cfg = WithProfile(0.0, 0.0, kSigma, 0);
  Learner l(cfg, 2);
  l.BeginEpisode(1, 17);
  const Observation o{{400, 500}, {500, 550}, {1500, 1000}};
  std::vector<double> errors;
  for (int k = 0; k < 2000; ++k) {
    const Vec2 e = l.Perceive(o).robot - o.robot;
    errors.push_back(e.x());
    errors.push_back(e.y());
  }
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sq = 0.0;
  for (double e : errors) sum += e;
  const double mean = sum / n;
  for (double e : errors) sq += (e - mean) * (e - mean);
  // Mean within 4 standard errors; (n-1) s^2 / sigma^2 ~ chi^2(n-1), within 4 of its standard
  // deviations sqrt(2 (n-1)) (normal approximation; n = 4000).
  EXPECT_LT(std::abs(mean), 4.0 * kSigma / std::sqrt(n));
  const double chi2 = sq / (kSigma * kSigma);
  EXPECT_LT(std::abs(chi2 - (n - 1)), 4.0 * std::sqrt(2.0 * (n - 1)));
  // The same episode seed gives the same draws.
  Learner again(cfg, 2);
  again.BeginEpisode(1, 17);
  EXPECT_DOUBLE_EQ((again.Perceive(o).robot - o.robot).x(), errors[0]);
}

TEST(LearnerProfile, FreshFromEpisodeResetsTheTableWhenThatEpisodeBegins) {
  config::LoadedConfig cfg = WithProfile(0.0, 0.0, 0.0, 2);
  cfg.config.mutable_learning()->mutable_q()->set_initial_q(0.25);
  Learner l(cfg, 2);
  const Vec2 goal{1500, 1000};
  l.BeginEpisode(1, 3);
  Observation o{{400, 500}, {500, 550}, goal};
  for (int k = 0; k < 20; ++k) {
    const Decision d = l.Act(o);
    o = {d.target, o.insect + Vec2(3, 1), goal};
  }
  l.EndEpisode(o, false);
  const QTable learned = l.table();
  ASSERT_NE(learned.values(), QTable(learned.states(), learned.actions(), 0.25).values());
  l.BeginEpisode(2, 4);
  const QTable fresh(learned.states(), learned.actions(), 0.25);
  EXPECT_EQ(l.table().values(), fresh.values());
  for (std::uint32_t s = 0; s < fresh.states(); ++s) {
    for (std::uint32_t a = 0; a < fresh.actions(); ++a) ASSERT_EQ(l.table().visits(s, a), 0u);
  }
  // Only that episode: a later episode keeps what was learned since.
  o = {{400, 500}, {500, 550}, goal};
  for (int k = 0; k < 5; ++k) {
    const Decision d = l.Act(o);
    o = {d.target, o.insect + Vec2(3, 1), goal};
  }
  l.EndEpisode(o, false);
  const QTable after = l.table();
  l.BeginEpisode(3, 5);
  EXPECT_EQ(l.table().values(), after.values());
}

}  // namespace
}  // namespace brids::agents
