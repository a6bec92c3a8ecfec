#include "simulator/world/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl/core/random_stream.hpp"
#include "simulator/world/episode_tally.hpp"

namespace brids::sim {
namespace {

using Commands = std::vector<RobotCommand>;

Commands HoldAll(std::size_t n) {
  Commands c(n);
  for (auto& x : c) x.hold = true;
  return c;
}

Vec2 GoalOf(const config::World& w) { return {w.goal().x_mm(), w.goal().y_mm()}; }

bool SameState(const WorldState& a, const WorldState& b) {
  if (a.robots.size() != b.robots.size() || a.iteration != b.iteration) return false;
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    if (a.robots[i].position != b.robots[i].position || a.robots[i].theta != b.robots[i].theta) {
      return false;
    }
  }
  return a.insect.position == b.insect.position && a.insect.theta == b.insect.theta &&
         a.insect_last_step == b.insect_last_step;
}

// Checks that no two bodies overlap and every body is inside the walls.
void ExpectValidBodies(const Simulator& sim, const std::string& where) {
  const auto& w = sim.world();
  const double rr = w.robot().body_radius_mm();
  const double ri = w.insect().body_radius_mm();
  const auto& s = sim.state();
  constexpr double kTol = 1e-6;
  auto inside = [&](const Vec2& p, double r) {
    return p.x() >= r - kTol && p.x() <= w.arena().width_mm() - r + kTol && p.y() >= r - kTol &&
           p.y() <= w.arena().height_mm() - r + kTol;
  };
  ASSERT_TRUE(inside(s.insect.position, ri)) << where << ": insect outside the arena";
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const Vec2& p = s.robots[i].position;
    ASSERT_TRUE(inside(p, rr)) << where << ": robot " << i + 1 << " outside the arena";
    ASSERT_GE((p - s.insect.position).norm(), rr + ri - kTol)
        << where << ": robot " << i + 1 << " overlaps the insect";
    for (std::size_t k = i + 1; k < s.robots.size(); ++k) {
      ASSERT_GE((p - s.robots[k].position).norm(), 2 * rr - kTol)
          << where << ": robots " << i + 1 << " and " << k + 1 << " overlap";
    }
  }
}

struct Spread {
  double mean = 0, sd = 0;
};
Spread MeanSd(const std::vector<double>& v) {
  Spread s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  return s;
}

TEST(Simulator, ResetIsDeterministicAndDiffersAcrossSeeds) {
  config::World w;
  w.mutable_start()->set_insect_jitter_mm(40);
  Simulator a(w, 3);
  Simulator b(w, 3);
  a.Reset(42);
  b.Reset(42);
  EXPECT_TRUE(SameState(a.state(), b.state()));
  b.Reset(43);
  EXPECT_FALSE(SameState(a.state(), b.state()));
  EXPECT_NE(a.state().insect.position, b.state().insect.position);  // jitter depends on the seed
}

TEST(Simulator, StartLayoutRespectsRingArenaAndBodies) {
  for (std::size_t robots : {1u, 3u, 10u}) {
    config::World w;
    w.mutable_start()->set_insect_jitter_mm(25);
    Simulator sim(w, robots);
    for (std::uint64_t seed = 0; seed < 30; ++seed) {
      sim.Reset(seed);
      const auto& s = sim.state();
      ASSERT_EQ(s.robots.size(), robots);
      EXPECT_EQ(s.iteration, 0u);
      EXPECT_LE(std::abs(s.insect.position.x() - 500.0), 25.0);
      EXPECT_LE(std::abs(s.insect.position.y() - 550.0), 25.0);
      for (const Pose2& r : s.robots) {
        const double d = (r.position - s.insect.position).norm();
        EXPECT_GE(d, w.start().robot_ring_min_mm() - 1e-9);
        EXPECT_LE(d, w.start().robot_ring_max_mm() + 1e-9);
      }
      ExpectValidBodies(sim, "seed " + std::to_string(seed));
    }
  }
}

TEST(Simulator, StartNearAWallStaysInsideArena) {
  config::World w;
  w.mutable_start()->mutable_insect()->set_x_mm(60);
  w.mutable_start()->mutable_insect()->set_y_mm(60);
  Simulator sim(w, 5);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    sim.Reset(seed);
    ExpectValidBodies(sim, "seed " + std::to_string(seed));
  }
}

TEST(Simulator, OvercrowdedRingIsReportedNamingTheRobot) {
  config::World w;
  w.mutable_start()->set_robot_ring_min_mm(100);
  w.mutable_start()->set_robot_ring_max_mm(110);  // room for ~9 robots of 70 mm
  EXPECT_NO_THROW(Simulator(w, 3));               // 3 fit
  try {
    Simulator crowded(w, 30);
    FAIL() << "placing 30 robots on a 10 mm wide ring must fail";
  } catch (const std::runtime_error& e) {
    // The robot that does not fit is named: a later one than the three that fit alone.
    const std::string what = e.what();
    const auto at = what.find("cannot place robot ");
    ASSERT_NE(at, std::string::npos) << what;
    const int robot = std::stoi(what.substr(at + std::string("cannot place robot ").size()));
    EXPECT_GE(robot, 4) << what;
    EXPECT_LE(robot, 30) << what;
  }
}

TEST(Simulator, RejectsBadParameters) {
  config::World ring;
  ring.mutable_start()->set_robot_ring_min_mm(400);
  ring.mutable_start()->set_robot_ring_max_mm(300);
  EXPECT_THROW(Simulator(ring, 3), std::invalid_argument);
  config::World nan;
  nan.mutable_insect()->set_speed_mm(std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(Simulator(nan, 3), std::invalid_argument);
  config::World outside;
  outside.mutable_start()->mutable_insect()->set_x_mm(5000);
  outside.mutable_start()->mutable_insect()->set_y_mm(500);
  EXPECT_THROW(Simulator(outside, 3), std::invalid_argument);
}

TEST(Simulator, RejectsBadCommandsAndLeavesStateUnchanged) {
  Simulator sim(config::World(), 3);
  sim.Reset(1);
  const WorldState before = sim.state();
  EXPECT_THROW(sim.Step(Commands(2)), std::invalid_argument);
  Commands c(3);
  c[1].target = {std::numeric_limits<double>::quiet_NaN(), 0};
  try {
    sim.Step(c);
    FAIL() << "NaN target accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("robot 2"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(SameState(before, sim.state()));
  c[1].hold = true;  // a held robot's target is ignored
  EXPECT_NO_THROW(sim.Step(c));
  EXPECT_EQ(sim.state().iteration, 1u);
  EXPECT_THROW(sim.SetRobotPose(3, Pose2{}), std::invalid_argument);
  EXPECT_THROW(sim.SetRobotPose(0, Pose2{{std::numeric_limits<double>::infinity(), 0}, 0}),
               std::invalid_argument);
}

TEST(Simulator, StepIsBitReproducible) {
  config::World w;
  Simulator a(w, 3);
  Simulator b(w, 3);
  Simulator c(w, 3);
  a.Reset(7);
  b.Reset(7);
  c.Reset(8);
  RandomStream rng(99, "commands", 0);
  bool differs = false;
  for (int k = 0; k < 300; ++k) {
    Commands cmd(3);
    for (std::size_t i = 0; i < 3; ++i) {
      cmd[i].target =
          a.state().robots[i].position + Vec2(rng.Uniform(-40, 40), rng.Uniform(-40, 40));
    }
    a.Step(cmd);
    b.Step(cmd);
    c.Step(cmd);
    ASSERT_TRUE(SameState(a.state(), b.state())) << "iteration " << k;
    differs = differs || !SameState(a.state(), c.state());
  }
  EXPECT_TRUE(differs);
}

TEST(Simulator, BoundedMoveNeverExceedsSpeedLimit) {
  config::World w;
  Simulator sim(w, 3);
  sim.Reset(3);
  const DiffDriveParams drive = DiffDriveParams::FromConfig(w.robot());
  const double limit = drive.max_speed_mm_s() * w.iteration_period_s();
  RandomStream rng(5, "targets", 0);
  double longest = 0;
  for (int k = 0; k < 200; ++k) {
    const std::vector<Pose2> before = sim.state().robots;
    Commands cmd(3);
    for (auto& c : cmd) c.target = {rng.Uniform(-500, 2700), rng.Uniform(-500, 2300)};
    sim.Step(cmd);
    for (std::size_t i = 0; i < 3; ++i) {
      const double moved = (sim.state().robots[i].position - before[i].position).norm();
      ASSERT_LE(moved, limit + 1e-9) << "robot " << i + 1 << " iteration " << k;
      longest = std::max(longest, moved);
    }
  }
  EXPECT_GT(longest, 0.99 * limit);  // far targets are approached at full speed
}

TEST(Simulator, ReachableTargetIsReachedAndHeadingFollowsMotion) {
  config::World w;
  Simulator sim(w, 1);
  sim.Reset(1);
  const Vec2 start = sim.state().robots[0].position;
  // Step away from the insect by less than one iteration's reach.
  const Vec2 away = (start - sim.state().insect.position).normalized();
  Commands cmd(1);
  cmd[0].target = start + 20.0 * away;
  sim.Step(cmd);
  EXPECT_NEAR((sim.state().robots[0].position - cmd[0].target).norm(), 0.0, 1e-9);
  EXPECT_NEAR(WrapPi(sim.state().robots[0].theta - std::atan2(away.y(), away.x())), 0.0, 1e-12);
}

TEST(Simulator, ContactsNeverLeaveBodiesOverlapping) {
  // Crowded small arena, robots pushing into each other, the insect and the walls.
  config::World w;
  w.mutable_arena()->set_width_mm(600);
  w.mutable_arena()->set_height_mm(500);
  w.mutable_start()->mutable_insect()->set_x_mm(300);
  w.mutable_start()->mutable_insect()->set_y_mm(250);
  w.mutable_start()->set_robot_ring_min_mm(60);
  w.mutable_start()->set_robot_ring_max_mm(250);
  w.mutable_insect()->set_speed_mm(15);
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    Simulator sim(w, 8);
    sim.Reset(seed);
    RandomStream rng(seed, "pushing", 0);
    for (int k = 0; k < 200; ++k) {
      Commands cmd(8);
      for (std::size_t i = 0; i < 8; ++i) {
        const std::uint32_t mode = rng.Index(3);
        if (mode == 0) {
          cmd[i].target = sim.state().insect.position;  // push into the insect
        } else if (mode == 1) {
          cmd[i].target = sim.state().robots[(i + 1) % 8].position;  // push into a robot
        } else {
          cmd[i].target = {rng.Uniform(-200, 800), rng.Uniform(-200, 700)};  // into a wall
        }
      }
      sim.Step(cmd);
      ExpectValidBodies(sim, "seed " + std::to_string(seed) + " iteration " + std::to_string(k));
    }
  }
}

TEST(Simulator, RobotCannotPassThroughInsect) {
  config::World w;
  w.mutable_insect()->set_speed_mm(0);  // keep the insect in place: only contacts matter
  w.mutable_insect()->set_noise_near_mm(0);
  w.mutable_insect()->set_noise_far_mm(0);
  w.mutable_insect()->set_walk_step_mm(0);
  Simulator sim(w, 1);
  sim.Reset(2);
  const Vec2 insect = sim.state().insect.position;
  sim.SetRobotPose(0, {insect - Vec2(120, 0), 0});
  Commands cmd(1);
  cmd[0].target = insect + Vec2(120, 0);  // straight through the insect's centre
  for (int k = 0; k < 10; ++k) {
    sim.Step(cmd);
    ExpectValidBodies(sim, "iteration " + std::to_string(k));
  }
  // Head-on, the slide has no tangential part: the robot stops at contact.
  EXPECT_NEAR(sim.state().robots[0].position.x(),
              insect.x() - w.robot().body_radius_mm() - w.insect().body_radius_mm(), 1e-3);
}

TEST(Simulator, PointBodiesPassThroughEachOther) {
  config::World w;
  w.mutable_robot()->set_body_radius_mm(0);
  w.mutable_insect()->set_body_radius_mm(0);
  w.mutable_insect()->set_speed_mm(0);
  w.mutable_insect()->set_noise_near_mm(0);
  w.mutable_insect()->set_noise_far_mm(0);
  Simulator sim(w, 2);
  sim.Reset(3);
  const Vec2 insect = sim.state().insect.position;
  sim.SetRobotPose(0, {insect - Vec2(20, 0), 0});
  sim.SetRobotPose(1, {insect + Vec2(20, 0), 0});
  Commands cmd(2);
  cmd[0].target = insect + Vec2(10, 0);  // through the insect and the other robot's path
  cmd[1].target = insect - Vec2(10, 0);
  sim.Step(cmd);
  EXPECT_NEAR((sim.state().robots[0].position - cmd[0].target).norm(), 0.0, 1e-9);
  EXPECT_NEAR((sim.state().robots[1].position - cmd[1].target).norm(), 0.0, 1e-9);
}

TEST(Simulator, WallsStopRobotsAndInsect) {
  config::World w;
  w.mutable_start()->mutable_insect()->set_x_mm(40);
  w.mutable_start()->mutable_insect()->set_y_mm(1000);
  w.mutable_insect()->set_walk_step_mm(30);  // fast random walk along the wall
  Simulator sim(w, 1);
  sim.Reset(4);
  Commands cmd(1);
  cmd[0].target = {-1000, 2500};  // beyond the upper-left corner
  for (int k = 0; k < 200; ++k) {
    sim.Step(cmd);
    ExpectValidBodies(sim, "iteration " + std::to_string(k));
  }
  const double r = w.robot().body_radius_mm();
  EXPECT_NEAR(sim.state().robots[0].position.x(), r, 1e-6);
  EXPECT_NEAR(sim.state().robots[0].position.y(), w.arena().height_mm() - r, 1e-6);
}

// REPEL: one robot kept at 'distance' behind the insect, opposite the goal. Returns the
// insect's steps projected on the goal direction ('along') and across it ('across').
void RepelSamples(double distance, std::vector<double>& along, std::vector<double>& across) {
  config::World w;
  Simulator sim(w, 1);
  const Vec2 goal = GoalOf(w);
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    sim.Reset(seed);
    for (int k = 0; k < 50; ++k) {
      const Vec2 insect = sim.state().insect.position;
      const Vec2 u = (goal - insect).normalized();
      sim.SetRobotPose(0, {insect - distance * u, 0});
      sim.Step(HoldAll(1));
      const Vec2 step = sim.state().insect_last_step;
      along.push_back(step.dot(u));
      across.push_back(step.x() * -u.y() + step.y() * u.x());
    }
  }
}

TEST(InsectRepel, RobotBehindDrivesInsectTowardGoal) {
  std::vector<double> along, across;
  RepelSamples(70, along, across);
  const Spread a = MeanSd(along);
  const Spread c = MeanSd(across);
  const double se = a.sd / std::sqrt(static_cast<double>(along.size()));
  const double speed = config::InsectModel().speed_mm();
  EXPECT_GT(a.mean, 10 * se);          // clearly toward the goal
  EXPECT_NEAR(a.mean, speed, 5 * se);  // at the model's speed
  EXPECT_NEAR(c.mean, 0.0, 5 * c.sd / std::sqrt(static_cast<double>(across.size())));
}

TEST(InsectRepel, NoiseGrowsWithRobotDistance) {
  const config::World w;
  const auto& m = w.insect();
  const double contact = w.robot().body_radius_mm() + m.body_radius_mm();
  const double near_d = contact + 3;
  const double far_d = m.reaction_radius_mm() - 3;
  std::vector<double> along_n, across_n, along_f, across_f;
  RepelSamples(near_d, along_n, across_n);
  RepelSamples(far_d, along_f, across_f);
  const double sd_near = MeanSd(across_n).sd;
  const double sd_far = MeanSd(across_f).sd;
  EXPECT_GT(sd_far, 1.5 * sd_near);
  // The spec: std-dev linear from noise_near at contact to noise_far at the reaction radius.
  auto expected = [&](double d) {
    return m.noise_near_mm() + (d - contact) / (m.reaction_radius_mm() - contact) *
                                   (m.noise_far_mm() - m.noise_near_mm());
  };
  EXPECT_NEAR(sd_near, expected(near_d), 0.1 * expected(near_d));
  EXPECT_NEAR(sd_far, expected(far_d), 0.1 * expected(far_d));
}

TEST(InsectRepel, RandomWalkWithoutNearbyRobot) {
  config::World w;
  w.mutable_start()->mutable_insect()->set_x_mm(1100);
  w.mutable_start()->mutable_insect()->set_y_mm(900);
  w.mutable_start()->set_robot_ring_min_mm(600);
  w.mutable_start()->set_robot_ring_max_mm(700);
  Simulator sim(w, 3);
  std::vector<double> lengths, turns;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    sim.Reset(seed);
    double heading = sim.state().insect.theta;
    for (int k = 0; k < 100; ++k) {
      sim.Step(HoldAll(3));
      lengths.push_back(sim.state().insect_last_step.norm());
      turns.push_back(WrapPi(sim.state().insect.theta - heading));
      heading = sim.state().insect.theta;
    }
  }
  EXPECT_NEAR(MeanSd(lengths).mean, w.insect().walk_step_mm(), 1e-9);
  const Spread t = MeanSd(turns);
  EXPECT_NEAR(t.sd, w.insect().walk_turn_rad(), 0.1 * w.insect().walk_turn_rad());
  // The walk moves along the body heading.
  const Vec2 last = sim.state().insect_last_step;
  EXPECT_NEAR(WrapPi(std::atan2(last.y(), last.x()) - sim.state().insect.theta), 0.0, 1e-9);
}

config::World OdorWorld() {
  config::World w;
  w.mutable_insect()->set_kind(config::InsectModel::ODOR);
  w.mutable_start()->mutable_insect()->set_x_mm(1100);
  w.mutable_start()->mutable_insect()->set_y_mm(900);
  return w;
}

TEST(InsectOdor, FollowsSprayingRobotAndStopsShort) {
  config::World w = OdorWorld();
  // A gap well beyond the contact distance (57 mm), so stopping short is the model's doing.
  w.mutable_insect()->set_odor_follow_gap_mm(120);
  Simulator sim(w, 1);
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    sim.Reset(seed);
    const Vec2 robot = sim.state().insect.position + Vec2(200, 0);  // inside the 250 mm range
    sim.SetRobotPose(0, {robot, 0});
    Commands cmd = HoldAll(1);
    cmd[0].odor = true;
    for (int k = 0; k < 150; ++k) sim.Step(cmd);
    const double d = (sim.state().insect.position - robot).norm();
    EXPECT_NEAR(d, w.insect().odor_follow_gap_mm(), 4 * w.insect().odor_noise_mm())
        << "seed " << seed;
    // Once at the source it rests.
    const Vec2 rest = sim.state().insect.position;
    sim.Step(cmd);
    EXPECT_EQ(sim.state().insect.position, rest) << "seed " << seed;
  }
}

TEST(InsectOdor, IgnoresNonSprayingOrFarRobot) {
  const config::World w = OdorWorld();
  for (double offset : {100.0, 400.0}) {
    Simulator sim(w, 1);
    std::vector<double> lengths;
    for (std::uint64_t seed = 0; seed < 10; ++seed) {
      sim.Reset(seed);
      const Vec2 robot = sim.state().insect.position + Vec2(offset, 0);
      sim.SetRobotPose(0, {robot, 0});
      Commands cmd = HoldAll(1);
      cmd[0].odor = offset > w.insect().odor_range_mm();  // sprays only when out of range
      for (int k = 0; k < 20; ++k) {
        sim.Step(cmd);
        lengths.push_back(sim.state().insect_last_step.norm());
      }
    }
    // A random walk: every step exactly walk_step_mm (nothing blocks it here).
    for (double l : lengths) ASSERT_NEAR(l, w.insect().walk_step_mm(), 1e-9) << offset;
  }
}

TEST(AgentProfile, SpeedFactorScalesTheLongestMove) {
  for (const auto motion : {config::World::STRAIGHT, config::World::DIFF_DRIVE}) {
    config::World w;
    w.set_robot_motion(motion);
    auto* slow = w.add_agent();
    slow->set_id(2);
    slow->set_speed_factor(0.5);
    Simulator sim(w, 2);
    sim.SetRobotPose(0, {{300, 300}, 0});
    sim.SetRobotPose(1, {{300, 1500}, 0});
    Commands cmd(2);
    cmd[0].target = {1900, 300};  // far away: both move their longest move
    cmd[1].target = {1900, 1500};
    sim.Step(cmd);
    const double nominal = sim.state().robots[0].position.x() - 300;
    const double halved = sim.state().robots[1].position.x() - 300;
    EXPECT_NEAR(halved, 0.5 * nominal, 1e-9) << motion;
    if (motion != config::World::STRAIGHT) continue;
    EXPECT_NEAR(nominal,
                DiffDriveParams::FromConfig(w.robot()).max_speed_mm_s() * w.iteration_period_s(),
                1e-9);
    // A target within its reach is reached exactly.
    cmd[1].target = sim.state().robots[1].position + Vec2(10, 0);
    const Vec2 want = cmd[1].target;
    sim.Step(cmd);
    EXPECT_EQ(sim.state().robots[1].position, want);
  }
}

TEST(AgentProfile, SprayerIsFollowedWhateverItsCommandSays) {
  config::World w = OdorWorld();
  w.mutable_insect()->set_odor_noise_mm(0);
  w.add_agent()->set_id(2);  // nominal entry: does not spray
  auto* sprayer = w.add_agent();
  sprayer->set_id(1);
  sprayer->set_sprays_odor(true);
  Simulator sim(w, 2);
  sim.Reset(3);
  const Vec2 insect = sim.state().insect.position;
  sim.SetRobotPose(0, {insect + Vec2(0, 200), 0});  // the sprayer, inside the odor range
  sim.SetRobotPose(1, {insect + Vec2(150, 0), 0});  // nearer, but does not spray
  sim.Step(HoldAll(2));                             // no command sets odor
  EXPECT_NEAR((sim.state().insect.position - insect - Vec2(0, w.insect().speed_mm())).norm(), 0.0,
              1e-9);
}

TEST(AgentProfile, BadIdsAndSpeedFactorsAreRejectedNamingTheField) {
  auto expect_reject = [](const config::World& w, const std::string& field) {
    try {
      Simulator sim(w, 3);
      FAIL() << "expected std::invalid_argument for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  config::World w;
  w.add_agent()->set_id(4);
  expect_reject(w, "world.agent[0].id");
  w.mutable_agent(0)->set_id(2);
  w.add_agent()->set_id(2);
  expect_reject(w, "world.agent[1].id");
  w.mutable_agent(1)->set_id(3);
  w.mutable_agent(1)->set_speed_factor(0);
  expect_reject(w, "world.agent[1].speed_factor");
}

TEST(Simulator, InsectArrivedAtRadiusBoundary) {
  config::World w;
  const double r = w.goal().arrival_radius_mm();
  w.mutable_start()->mutable_insect()->set_x_mm(w.goal().x_mm() + r);
  w.mutable_start()->mutable_insect()->set_y_mm(w.goal().y_mm());
  Simulator on(w, 3);
  on.Reset(1);
  EXPECT_DOUBLE_EQ(on.InsectGoalDistance(), r);
  EXPECT_TRUE(on.InsectArrived());
  w.mutable_start()->mutable_insect()->set_x_mm(w.goal().x_mm() + r + 1e-6);
  Simulator off(w, 3);
  off.Reset(1);
  EXPECT_FALSE(off.InsectArrived());
}

TEST(Simulator, DiffDriveModeMovesLikeAnEpuck) {
  config::World w;
  w.set_robot_motion(config::World::DIFF_DRIVE);
  Simulator sim(w, 1);
  sim.Reset(5);
  const DiffDriveParams drive = DiffDriveParams::FromConfig(w.robot());
  const double limit = drive.max_speed_mm_s() * w.iteration_period_s();
  const Vec2 start = sim.state().robots[0].position;
  const Vec2 target = start + 150.0 * (start - sim.state().insect.position).normalized();
  Commands cmd(1);
  cmd[0].target = target;
  for (int k = 0; k < 40; ++k) {
    const Vec2 before = sim.state().robots[0].position;
    sim.Step(cmd);
    ASSERT_LE((sim.state().robots[0].position - before).norm(), limit + 1e-9);
    ExpectValidBodies(sim, "iteration " + std::to_string(k));
  }
  EXPECT_LE((sim.state().robots[0].position - target).norm(), 3.0);
}

// A real-time timeout: the frame writer truncates at the last recorded frame; arrival wins.
TEST(EpisodeTally, TruncateEndsTheEpisodeAtTheLastFrameUntilReset) {
  config::World w;
  EpisodeTally tally(w, 500, /*end_on_arrival=*/true);
  tally.Record(1, {0, 0});
  EXPECT_FALSE(tally.Outcome().truncated);
  tally.Truncate();
  EXPECT_TRUE(tally.Outcome().truncated);
  EXPECT_FALSE(tally.Outcome().terminated);
  EXPECT_EQ(tally.frame(), 1u);
  tally.Reset();
  EXPECT_FALSE(tally.Outcome().truncated);
  tally.Record(1, GoalOf(w));
  tally.Truncate();
  EXPECT_TRUE(tally.Outcome().terminated);
  EXPECT_FALSE(tally.Outcome().truncated);
}

// runtime.episode_timeout_s: the episode is truncated by the first frame written at or past the
// timeout after its start, on the caller's clock; only in REAL_TIME.
TEST(EpisodeTally, TimeoutTruncatesOnTheFrameWritersClockInRealTimeOnly) {
  config::Config c;
  c.mutable_episode()->set_iterations(500);
  c.mutable_runtime()->set_episode_timeout_s(2.0);
  c.mutable_runtime()->set_mode(config::Runtime::REAL_TIME);
  EpisodeTally tally = EpisodeTally::FromConfig(c);
  tally.Reset(10.0);
  tally.Tick(11.99);
  tally.Record(1, {0, 0});
  EXPECT_FALSE(tally.Outcome().truncated);
  tally.Tick(12.0);
  tally.Record(2, {0, 0});
  EXPECT_TRUE(tally.Outcome().truncated);
  EXPECT_EQ(tally.frame(), 2u);
  tally.Reset(20.0);  // the next episode has its own start
  tally.Tick(21.0);
  EXPECT_FALSE(tally.Outcome().truncated);
  tally.Tick(22.5);
  EXPECT_TRUE(tally.Outcome().truncated);

  c.mutable_runtime()->set_mode(config::Runtime::LOCKSTEP);  // frames, not clocks
  EpisodeTally lockstep = EpisodeTally::FromConfig(c);
  lockstep.Reset(0.0);
  lockstep.Tick(1e6);
  lockstep.Record(1, {0, 0});
  EXPECT_FALSE(lockstep.Outcome().truncated);
  c.mutable_runtime()->set_mode(config::Runtime::REAL_TIME);
  c.mutable_runtime()->set_episode_timeout_s(0);  // 0 = only the iteration cap
  EpisodeTally no_timeout = EpisodeTally::FromConfig(c);
  no_timeout.Reset(0.0);
  no_timeout.Tick(1e6);
  EXPECT_FALSE(no_timeout.Outcome().truncated);
}

// A frame writer that skips frames (the tracker publishes nothing from a rejected camera frame)
// gets the mean insect-goal distance over the frames it recorded, not over the frame numbers.
TEST(EpisodeTally, MeanDistanceIsOverTheRecordedFramesWhenSomeAreSkipped) {
  config::World w;
  EpisodeTally tally(w, 500, /*end_on_arrival=*/false);
  const Vec2 goal = GoalOf(w);
  tally.Record(1, goal + Vec2(100, 0));
  tally.Record(4, goal + Vec2(0, 300));  // frames 2 and 3 skipped
  EXPECT_EQ(tally.frame(), 4u);
  EXPECT_DOUBLE_EQ(tally.Outcome().mean_insect_goal_distance_mm, 200.0);
}

// A node that joins an episode already running (started after its START was stamped: a
// restarted tracker or simulator) times runtime.episode_timeout_s from the START's stamp, not
// from its own start; a node that was running when the START was stamped, or a START without a
// stamp, from the START's arrival. Wall clock in ns, the tally's clock in s (another epoch).
TEST(EpisodeTally, AJoinerTimesTheEpisodeFromItsStartStamp) {
  constexpr std::int64_t kS = 1'000'000'000;
  constexpr std::int64_t stamp = 1'700'000'000 * kS;    // START written at this wall time
  const std::int64_t now_ns = stamp + 3 * kS + kS / 2;  // 3.5 s later
  constexpr double now_s = 500.0;                       // the joiner's monotonic clock now
  // Started 1 s after the START: the episode began 3.5 s ago on its clock.
  EXPECT_DOUBLE_EQ(EpisodeStartS(now_s, now_ns, stamp, stamp + kS), 496.5);
  // Running before the START (it arrived now), no stamp, a stamp ahead of this clock: now.
  EXPECT_DOUBLE_EQ(EpisodeStartS(now_s, now_ns, stamp, stamp - kS), now_s);
  EXPECT_DOUBLE_EQ(EpisodeStartS(now_s, now_ns, 0, stamp + kS), now_s);
  EXPECT_DOUBLE_EQ(EpisodeStartS(now_s, stamp - kS, stamp, stamp + kS), now_s);

  // With a 5 s timeout the joiner truncates at 501.5 s on its clock (1.5 s after it joined),
  // not at 505 s.
  config::Config c;
  c.mutable_runtime()->set_mode(config::Runtime::REAL_TIME);
  c.mutable_runtime()->set_episode_timeout_s(5.0);
  EpisodeTally tally = EpisodeTally::FromConfig(c);
  tally.Reset(EpisodeStartS(now_s, now_ns, stamp, stamp + kS));
  for (const double t : {now_s, 501.49}) {
    tally.Tick(t);
    EXPECT_FALSE(tally.Outcome().truncated) << t;
  }
  tally.Tick(501.5);
  EXPECT_TRUE(tally.Outcome().truncated);
  // Joined after the timeout had passed: the first frame it writes ends the episode.
  tally.Reset(EpisodeStartS(now_s, stamp + 6 * kS, stamp, stamp + kS));
  tally.Tick(now_s);
  tally.Record(1, {0, 0});
  EXPECT_TRUE(tally.Outcome().truncated);
}

}  // namespace
}  // namespace brids::sim
