#include "agents/learning/learner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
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

namespace brids::agents {
namespace {

// Issue 20: the learners beyond the thesis, on hand-worked cases. Normal reward, team credit,
// alpha 0.5, gamma 0.8, initial Q 0: the insect walks 6 mm straight at the goal every frame, so
// every reward is exactly 1, and the robot stands 80 mm from the insect at a different bearing
// in every frame (quarter turns), so consecutive frames are distinct states.
namespace hand_worked {

const Vec2 kGoal{1500, 1000};

Observation Frame(int k) {
  const Vec2 start{500, 550};
  const Vec2 dir = (kGoal - start).normalized();
  const Vec2 insect = start + 6.0 * k * dir;
  const double bearing = std::atan2(dir.y(), dir.x()) + k * std::numbers::pi / 2.0;
  return {insect + 80.0 * Vec2(std::cos(bearing), std::sin(bearing)), insect, kGoal};
}

config::LoadedConfig Greedy(double lambda, std::uint32_t sweeps) {
  config::LoadedConfig c = NormalRewardConfig();
  c.config.mutable_learning()->mutable_q()->set_epsilon(0.0);
  c.config.mutable_learning()->mutable_q()->set_trace_lambda(lambda);
  c.config.mutable_learning()->mutable_q()->set_replay_sweeps(sweeps);
  return c;
}

// Episode 1 of the hand-worked cases: frames 0-2 acted on, frame 3 ends it (not terminal).
// Returns the actions taken in frames 0-2.
std::vector<std::uint32_t> PlayEpisodeOne(Learner& l) {
  l.BeginEpisode(1, 3);
  std::vector<std::uint32_t> a;
  for (int k = 0; k < 3; ++k) a.push_back(l.Act(Frame(k)).action);
  l.EndEpisode(Frame(3), false);
  return a;
}

}  // namespace hand_worked

TEST(LearnerHandWorked, FramesAreDistinctStatesWithRewardOne) {
  Learner l(hand_worked::Greedy(0.0, 0), 1);
  std::vector<std::uint32_t> s;
  for (int k = 0; k < 4; ++k) s.push_back(l.states().Encode(hand_worked::Frame(k)));
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) EXPECT_NE(s[i], s[j]) << i << " " << j;
  }
  l.BeginEpisode(1, 3);
  l.Act(hand_worked::Frame(0));
  l.Act(hand_worked::Frame(1));
  EXPECT_NEAR(l.last_reward(), 1.0, 1e-12);
}

TEST(LearnerHandWorked, WatkinsTraceCarriesTheSecondTdErrorBackToTheFirstPair) {
  // lambda 0.5. Step 1: delta = 1 + 0.8 * 0 - 0 = 1, Q(s0,a0) = 0.5; a1 is greedy (its row is
  // all 0), so e(s0,a0) = 0.8 * 0.5 = 0.4. Step 2: delta = 1 + 0 - 0 = 1: Q(s1,a1) = 0.5 and
  // Q(s0,a0) = 0.5 + 0.5 * 1 * 0.4 = 0.7. One-step Q-learning leaves Q(s0,a0) at 0.5.
  for (const double lambda : {0.5, 0.0}) {
    Learner l(hand_worked::Greedy(lambda, 0), 1);
    l.BeginEpisode(1, 3);
    const Decision d0 = l.Act(hand_worked::Frame(0));
    const Decision d1 = l.Act(hand_worked::Frame(1));
    l.Act(hand_worked::Frame(2));
    const std::uint32_t s0 = l.states().Encode(hand_worked::Frame(0));
    const std::uint32_t s1 = l.states().Encode(hand_worked::Frame(1));
    EXPECT_DOUBLE_EQ(l.table().at(s0, d0.action), lambda > 0 ? 0.7 : 0.5) << lambda;
    EXPECT_DOUBLE_EQ(l.table().at(s1, d1.action), 0.5) << lambda;
    // Only the pairs taken count visits; nothing else moved.
    EXPECT_EQ(l.table().visit_counts().sum(), 2u);
    EXPECT_DOUBLE_EQ(l.table().values().sum(), lambda > 0 ? 1.2 : 1.0) << lambda;
  }
}

TEST(LearnerHandWorked, WatkinsTraceIsCutByAnExploratoryAction) {
  // Q(s1, g) = 0.3 for one action g, epsilon 1: every action is random. Find a seed whose
  // action in s1 is not g (an exploratory one). Step 1: delta = 1 + 0.8 * 0.3 = 1.24,
  // Q(s0,a0) = 0.62; a1 != g cuts the trace, so step 2 leaves Q(s0,a0) at 0.62 (with the trace
  // it would gain 0.5 * 1 * 0.4 = 0.2).
  config::LoadedConfig cfg = hand_worked::Greedy(0.5, 0);
  cfg.config.mutable_learning()->mutable_q()->set_epsilon(1.0);
  const std::uint32_t g = 5;
  bool checked_cut = false, checked_greedy = false;
  for (std::uint64_t seed = 1; seed < 200 && !(checked_cut && checked_greedy); ++seed) {
    Learner l(cfg, 1);
    const std::uint32_t s0 = l.states().Encode(hand_worked::Frame(0));
    const std::uint32_t s1 = l.states().Encode(hand_worked::Frame(1));
    QTable::Values v = l.table().values();
    v(s1, g) = 0.3;
    l.mutable_table().SetValues(v);
    l.BeginEpisode(1, seed);
    const Decision d0 = l.Act(hand_worked::Frame(0));
    const Decision d1 = l.Act(hand_worked::Frame(1));
    EXPECT_DOUBLE_EQ(l.table().at(s0, d0.action), 0.62);
    l.Act(hand_worked::Frame(2));
    if (d1.action != g) {
      EXPECT_DOUBLE_EQ(l.table().at(s0, d0.action), 0.62) << "seed " << seed;
      checked_cut = true;
    } else {
      // The random action happened to be the greedy one: the trace survives. Step 2's
      // delta = 1 + 0 - 0.3 = 0.7: Q(s0,a0) = 0.62 + 0.5 * 0.7 * 0.4 = 0.76.
      EXPECT_DOUBLE_EQ(l.table().at(s0, d0.action), 0.76) << "seed " << seed;
      checked_greedy = true;
    }
  }
  EXPECT_TRUE(checked_cut);
  EXPECT_TRUE(checked_greedy);
}

TEST(LearnerHandWorked, BackwardReplayPropagatesTheEpisodeInOneSweep) {
  // Real updates: Q(s0,a0) = Q(s1,a1) = Q(s2,a2) = 0.5 (the third on EndEpisode, toward s3).
  // One backward sweep: Q(s2,a2) = 0.5 + 0.5 (1 + 0 - 0.5) = 0.75;
  // Q(s1,a1) = 0.5 + 0.5 (1 + 0.8 * 0.75 - 0.5) = 1.05; Q(s0,a0) = 0.5 + 0.5 (1 + 0.8 * 1.05 -
  // 0.5) = 1.17. Forward: Q(s0,a0) = 0.5 + 0.5 (1 + 0.8 * 0.5 - 0.5) = 0.95, Q(s1,a1) = 0.95,
  // Q(s2,a2) = 0.75. Replay counts no visits.
  for (const bool backward : {true, false}) {
    config::LoadedConfig cfg = hand_worked::Greedy(0.0, 1);
    cfg.config.mutable_learning()->mutable_q()->set_replay_order(
        backward ? config::QLearning::BACKWARD : config::QLearning::FORWARD);
    Learner l(cfg, 1);
    l.BeginEpisode(1, 3);
    std::vector<std::uint32_t> a;
    for (int k = 0; k < 3; ++k) a.push_back(l.Act(hand_worked::Frame(k)).action);
    const auto s = [&](int k) { return l.states().Encode(hand_worked::Frame(k)); };
    EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), 0.5);  // no replay before the episode ends
    l.EndEpisode(hand_worked::Frame(3), false);
    EXPECT_DOUBLE_EQ(l.table().at(s(2), a[2]), 0.75) << backward;
    EXPECT_DOUBLE_EQ(l.table().at(s(1), a[1]), backward ? 1.05 : 0.95) << backward;
    EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), backward ? 1.17 : 0.95) << backward;
    EXPECT_EQ(l.table().visit_counts().sum(), 3u);
  }
}

TEST(LearnerHandWorked, ReplayOfTheEpisodeSoFarBeforeAShareWithinIt) {
  // After frames 0-2 the real updates give Q(s0,a0) = Q(s1,a1) = 0.5 (a2 is pending). One
  // backward sweep of those two: Q(s1,a1) = 0.5 + 0.5 (1 + 0.8 * 0 - 0.5) = 0.75, then
  // Q(s0,a0) = 0.5 + 0.5 (1 + 0.8 * 0.75 - 0.5) = 1.05. EndEpisode: the real update
  // Q(s2,a2) = 0.5, then the sweep of all three: Q(s2,a2) = 0.75; Q(s1,a1) = 0.75 + 0.5 (1 +
  // 0.8 * 0.75 - 0.75) = 1.175; Q(s0,a0) = 1.05 + 0.5 (1 + 0.8 * 1.175 - 1.05) = 1.495.
  Learner l(hand_worked::Greedy(0.0, 1), 1);
  l.BeginEpisode(1, 3);
  std::vector<std::uint32_t> a;
  for (int k = 0; k < 3; ++k) a.push_back(l.Act(hand_worked::Frame(k)).action);
  const auto s = [&](int k) { return l.states().Encode(hand_worked::Frame(k)); };
  l.ReplayEpisodeSoFar();
  EXPECT_DOUBLE_EQ(l.table().at(s(1), a[1]), 0.75);
  EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), 1.05);
  EXPECT_DOUBLE_EQ(l.table().at(s(2), a[2]), 0.0);
  l.EndEpisode(hand_worked::Frame(3), false);
  EXPECT_DOUBLE_EQ(l.table().at(s(2), a[2]), 0.75);
  EXPECT_DOUBLE_EQ(l.table().at(s(1), a[1]), 1.175);
  EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), 1.495);
  EXPECT_EQ(l.table().visit_counts().sum(), 3u);  // replay counts no visits
  // Evaluation mode: nothing.
  Learner e(hand_worked::Greedy(0.0, 1), 1);
  e.SetEvaluationMode(true);
  e.BeginEpisode(1, 3);
  for (int k = 0; k < 3; ++k) e.Act(hand_worked::Frame(k));
  e.ReplayEpisodeSoFar();
  EXPECT_EQ(e.table().values().cwiseAbs().maxCoeff(), 0.0);
}

TEST(LearnerHandWorked, TwoReplaySweepsAndATerminalTransition) {
  // end_on_arrival's terminal step has no bootstrap: real updates give 0.5, 0.5 and
  // Q(s2,a2) = 0.5 (target 1). Sweep 1 (backward): 0.5 + 0.5 (1 - 0.5) = 0.75, then
  // 0.5 + 0.5 (1.6 - 0.5) = 1.05, then 1.17 as above. Sweep 2: Q(s2,a2) = 0.75 + 0.5 (1 - 0.75)
  // = 0.875; Q(s1,a1) = 1.05 + 0.5 (1 + 0.7 - 1.05) = 1.375; Q(s0,a0) = 1.17 + 0.5 (1 + 1.1 -
  // 1.17) = 1.635.
  Learner l(hand_worked::Greedy(0.0, 2), 1);
  l.BeginEpisode(1, 3);
  std::vector<std::uint32_t> a;
  for (int k = 0; k < 3; ++k) a.push_back(l.Act(hand_worked::Frame(k)).action);
  l.EndEpisode(hand_worked::Frame(3), true);
  const auto s = [&](int k) { return l.states().Encode(hand_worked::Frame(k)); };
  EXPECT_DOUBLE_EQ(l.table().at(s(2), a[2]), 0.875);
  EXPECT_DOUBLE_EQ(l.table().at(s(1), a[1]), 1.375);
  EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), 1.635);
}

TEST(LearnerHandWorked, ReplayMemoryReplaysThePreviousEpisodeFirstThenThisOne) {
  // replay_memory_episodes 1, one backward sweep. Episode 1 (frames 0-3) as in
  // BackwardReplayPropagatesTheEpisodeInOneSweep: Q(s0,a0) 1.17, Q(s1,a1) 1.05, Q(s2,a2) 0.75.
  // Episode 2 is one step, frame 0 -> frame 1; s0's greedy action is a0 again (1.17 is its
  // row's maximum). Real update: Q(s0,a0) = 1.17 + 0.5 (1 + 0.8 * 1.05 - 1.17) = 1.505. The
  // sweep replays episode 1 first (backward): Q(s2,a2) = 0.75 + 0.5 (1 - 0.75) = 0.875,
  // Q(s1,a1) = 1.05 + 0.5 (1 + 0.7 - 1.05) = 1.375, Q(s0,a0) = 1.505 + 0.5 (1 + 1.1 - 1.505) =
  // 1.8025; then episode 2's transition: Q(s0,a0) = 1.8025 + 0.5 (2.1 - 1.8025) = 1.95125.
  // (This episode first, then the memory, would give 1.88625.) Without memory episode 2's
  // sweep is its own transition only: Q(s0,a0) = 1.505 + 0.5 (1 + 0.84 - 1.505) = 1.6725,
  // Q(s1,a1) stays 1.05.
  for (const std::uint32_t memory : {1u, 0u}) {
    config::LoadedConfig cfg = hand_worked::Greedy(0.0, 1);
    cfg.config.mutable_learning()->mutable_q()->set_replay_memory_episodes(memory);
    Learner l(cfg, 1);
    const auto s = [&](int k) { return l.states().Encode(hand_worked::Frame(k)); };
    const std::vector<std::uint32_t> a = hand_worked::PlayEpisodeOne(l);
    ASSERT_DOUBLE_EQ(l.table().at(s(0), a[0]), 1.17);
    l.BeginEpisode(2, 4);
    EXPECT_EQ(l.Act(hand_worked::Frame(0)).action, a[0]);
    l.EndEpisode(hand_worked::Frame(1), false);
    EXPECT_DOUBLE_EQ(l.table().at(s(2), a[2]), memory ? 0.875 : 0.75) << memory;
    EXPECT_DOUBLE_EQ(l.table().at(s(1), a[1]), memory ? 1.375 : 1.05) << memory;
    EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), memory ? 1.95125 : 1.6725) << memory;
    EXPECT_EQ(l.table().visit_counts().sum(), 4u);  // replay counts no visits
  }
}

TEST(LearnerHandWorked, RollBackEpisodeUndoesAnAttemptThatEndedTableAndMemoryAlike) {
  // replay_memory_episodes 1, replay_sweeps 1 and replay_sweeps_after_merge 1. Episode 2 is
  // played, ended (its transitions now in the memory, a replay after the merge due), then
  // rolled back (an ABORT of episode 2 after this agent finished it) and played again: the
  // learner must end exactly like one that played episode 2 once. Without the roll-back of the
  // memory the rerun replays the aborted attempt too, and BeginEpisode of the rerun replays it
  // on the table again.
  config::LoadedConfig cfg = hand_worked::Greedy(0.0, 1);
  cfg.config.mutable_learning()->mutable_q()->set_replay_memory_episodes(1);
  cfg.config.mutable_learning()->mutable_q()->set_replay_sweeps_after_merge(1);
  const auto play_two = [](Learner& l) {
    l.BeginEpisode(2, 4);
    l.Act(hand_worked::Frame(0));
    l.Act(hand_worked::Frame(1));
    l.EndEpisode(hand_worked::Frame(2), false);
  };
  Learner once(cfg, 1);
  hand_worked::PlayEpisodeOne(once);
  play_two(once);
  once.BeginEpisode(3, 5);
  Learner again(cfg, 1);
  hand_worked::PlayEpisodeOne(again);
  play_two(again);
  ASSERT_NE(again.table().values(), once.table().values());  // episode 3 replayed after it
  again.RollBackEpisode();
  play_two(again);
  again.BeginEpisode(3, 5);
  EXPECT_EQ(again.table().values(), once.table().values());
  EXPECT_EQ(again.table().visit_counts(), once.table().visit_counts());
}

TEST(LearnerHandWorked, ReplayAfterTheMergeRunsOnTheAdoptedTableOncePerEpisode) {
  // replay_sweeps 0 (no replay at the episode's end), replay_sweeps_after_merge 1. Episode 1:
  // real updates Q = 0.5 for (s0,a0), (s1,a1), (s2,a2). The "merge" halves them: 0.25 each.
  // BeginEpisode(2) replays episode 1 backward on that table: Q(s2,a2) = 0.25 + 0.5 (1 - 0.25)
  // = 0.625, Q(s1,a1) = 0.25 + 0.5 (1 + 0.8 * 0.625 - 0.25) = 0.875, Q(s0,a0) = 0.25 + 0.5 (1 +
  // 0.7 - 0.25) = 0.975, with or without a replay memory (episode 1 is the only one). A rerun
  // of episode 2 (an abort) does not replay again, even with episode 1 still in the memory;
  // with replay_memory_episodes 0 episode 1 is not remembered after episode 2 began.
  config::LoadedConfig cfg = hand_worked::Greedy(0.0, 0);
  cfg.config.mutable_learning()->mutable_q()->set_replay_sweeps_after_merge(1);
  for (const std::uint32_t memory : {0u, 1u}) {
    config::LoadedConfig c = cfg;
    c.config.mutable_learning()->mutable_q()->set_replay_memory_episodes(memory);
    Learner l(c, 1);
    const auto s = [&](int k) { return l.states().Encode(hand_worked::Frame(k)); };
    const std::vector<std::uint32_t> a = hand_worked::PlayEpisodeOne(l);
    EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), 0.5);  // nothing replayed at the episode's end
    const QTable::Values merged = l.table().values() / 2.0;
    l.mutable_table().SetValues(merged);
    l.BeginEpisode(2, 4);
    EXPECT_DOUBLE_EQ(l.table().at(s(2), a[2]), 0.625) << memory;
    EXPECT_DOUBLE_EQ(l.table().at(s(1), a[1]), 0.875) << memory;
    EXPECT_DOUBLE_EQ(l.table().at(s(0), a[0]), 0.975) << memory;
    EXPECT_EQ(l.table().visit_counts().sum(), 3u);
    const QTable::Values replayed = l.table().values();
    l.BeginEpisode(2, 4);  // the rerun of an aborted episode 2
    EXPECT_EQ(l.table().values(), replayed) << memory;
    if (memory > 0) continue;
    l.EndEpisode(hand_worked::Frame(0), false);  // no action taken: nothing to learn
    l.BeginEpisode(3, 5);
    EXPECT_EQ(l.table().values(), replayed);
  }

  // Evaluation mode replays nothing; a newcomer's reset leaves its fresh table alone.
  Learner e(cfg, 1);
  e.SetEvaluationMode(true);
  hand_worked::PlayEpisodeOne(e);
  e.BeginEpisode(2, 4);
  EXPECT_EQ(e.table().values().cwiseAbs().maxCoeff(), 0.0);
  config::LoadedConfig newcomer = cfg;
  config::AgentProfile* p = newcomer.config.mutable_world()->add_agent();
  p->set_id(1);
  p->set_fresh_from_episode(2);
  Learner n(newcomer, 1);
  hand_worked::PlayEpisodeOne(n);
  n.BeginEpisode(2, 4);
  EXPECT_EQ(n.table().values().cwiseAbs().maxCoeff(), 0.0);
}

TEST(LearnerHandWorked, EvaluationModeNeitherTracesNorReplays) {
  Learner l(hand_worked::Greedy(0.8, 5), 1);
  l.SetEvaluationMode(true);
  l.BeginEpisode(1, 3);
  for (int k = 0; k < 3; ++k) l.Act(hand_worked::Frame(k));
  l.EndEpisode(hand_worked::Frame(3), false);
  EXPECT_EQ(l.table().values().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(l.table().visit_counts().sum(), 0u);
}

}  // namespace
}  // namespace brids::agents
