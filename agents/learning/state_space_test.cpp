#include "agents/learning/state_space.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>

namespace brids::agents {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

config::StateSpace Cfg(config::StateSpace::BearingFrame frame) {
  config::StateSpace c;
  c.set_frame(frame);
  return c;
}

TEST(StateSpace, ThesisShapeIs640States) {
  const StateSpace s(Cfg(config::StateSpace::WORLD));
  EXPECT_EQ(s.distance_bins(), 5u);
  EXPECT_EQ(s.size(), 640u);
}

TEST(StateSpace, DistanceBinEdgesBelongToTheUpperBin) {
  const StateSpace s(Cfg(config::StateSpace::WORLD));
  EXPECT_EQ(s.DistanceBin(0.0), 0u);
  EXPECT_EQ(s.DistanceBin(9.999), 0u);
  EXPECT_EQ(s.DistanceBin(10.0), 1u);
  EXPECT_EQ(s.DistanceBin(29.999), 1u);
  EXPECT_EQ(s.DistanceBin(30.0), 2u);
  EXPECT_EQ(s.DistanceBin(60.0), 3u);
  EXPECT_EQ(s.DistanceBin(99.999), 3u);
  EXPECT_EQ(s.DistanceBin(100.0), 4u);
  EXPECT_EQ(s.DistanceBin(1e9), 4u);
}

TEST(StateSpace, ConfiguredEdges) {
  config::StateSpace c;
  c.add_distance_edges_mm(80);
  c.add_distance_edges_mm(150);
  const StateSpace s(c);
  EXPECT_EQ(s.distance_bins(), 3u);
  EXPECT_EQ(s.size(), 3u * 16 * 8);
  EXPECT_EQ(s.DistanceBin(79), 0u);
  EXPECT_EQ(s.DistanceBin(150), 2u);
}

TEST(StateSpace, AngleBinsAreCentredAndWrap) {
  // 16 bins of 22.5 deg: bin 0 is [-11.25, 11.25).
  EXPECT_EQ(AngleBin(0.0, 16), 0u);
  EXPECT_EQ(AngleBin(11.24 * kDeg, 16), 0u);
  EXPECT_EQ(AngleBin(11.26 * kDeg, 16), 1u);
  EXPECT_EQ(AngleBin(-11.24 * kDeg, 16), 0u);
  EXPECT_EQ(AngleBin(-11.26 * kDeg, 16), 15u);
  EXPECT_EQ(AngleBin(kTwoPi - 1e-12, 16), 0u);
  EXPECT_EQ(AngleBin(kTwoPi, 16), 0u);
  EXPECT_EQ(AngleBin(-kTwoPi - 1e-12, 16), 0u);
  EXPECT_EQ(AngleBin(180 * kDeg, 16), 8u);
  EXPECT_EQ(AngleBin(90 * kDeg, 8), 2u);
  EXPECT_EQ(AngleBin(7 * kTwoPi + 90 * kDeg, 8), 2u);
}

TEST(StateSpace, EncodeDecodeRoundTripsEveryState) {
  const StateSpace s(Cfg(config::StateSpace::WORLD));
  for (std::uint32_t i = 0; i < s.size(); ++i) {
    const auto p = s.Decode(i);
    EXPECT_EQ((p.distance * 16 + p.theta) * 8 + p.phi, i);
  }
  EXPECT_THROW((void)s.Decode(640), std::out_of_range);
}

TEST(StateSpace, WorldFrameBinsWorldBearings) {
  const StateSpace s(Cfg(config::StateSpace::WORLD));
  // Goal straight up from the insect (theta = 90 deg -> bin 4 of 16), robot 50 mm to the
  // insect's left (phi = 180 deg -> bin 4 of 8), 50 mm away (distance bin 30..60 = 2).
  const Observation o{{950, 500}, {1000, 500}, {1000, 1500}};
  const auto p = s.Decode(s.Encode(o));
  EXPECT_EQ(p.distance, 2u);
  EXPECT_EQ(p.theta, 4u);
  EXPECT_EQ(p.phi, 4u);
}

TEST(StateSpace, GoalRelativeFrameIsRotationInvariant) {
  const StateSpace rel(Cfg(config::StateSpace::GOAL_RELATIVE));
  const StateSpace world(Cfg(config::StateSpace::WORLD));
  const Vec2 insect{1000, 800};
  const Vec2 goal_offset{400, 100};
  const Vec2 robot_offset{-70, -30};
  std::uint32_t first = 0;
  std::uint32_t world_first = 0;
  for (int k = 0; k < 12; ++k) {
    const double a = k * 30 * kDeg;
    const Eigen::Rotation2Dd rot(a);
    const Observation o{insect + rot * robot_offset, insect, insect + rot * goal_offset};
    const std::uint32_t st = rel.Encode(o);
    EXPECT_EQ(rel.Decode(st).theta, 0u) << "goal direction is always theta bin 0";
    if (k == 0) {
      first = st;
      world_first = world.Encode(o);
    } else {
      EXPECT_EQ(st, first) << "rotation by " << k * 30 << " deg";
    }
    if (k == 6) {
      EXPECT_NE(world.Encode(o), world_first) << "world frame sees the rotation";
    }
  }
}

TEST(StateSpace, SurfaceDistanceSubtractsBodyRadii) {
  config::StateSpace c = Cfg(config::StateSpace::WORLD);
  c.set_distance_to_surface(true);
  const StateSpace s(c, 35, 22);
  EXPECT_EQ(s.Decode(s.Encode({{1065, 500}, {1000, 500}, {0, 0}})).distance, 0u);  // 65-57 = 8
  EXPECT_EQ(s.Decode(s.Encode({{1060, 500}, {1000, 500}, {0, 0}})).distance, 0u);
  EXPECT_EQ(s.Decode(s.Encode({{1090, 500}, {1000, 500}, {0, 0}})).distance, 2u);  // 33
}

// INSECT_GOAL: the robot's position relative to the insect in the insect->goal frame.
config::StateSpace InsectGoal(std::initializer_list<double> behind_edges_deg = {}) {
  config::StateSpace c = Cfg(config::StateSpace::INSECT_GOAL);
  for (const double e : behind_edges_deg) c.add_behind_edges_deg(e);
  return c;
}

// A robot at 'distance' from the insect, at 'from_behind' degrees counter-clockwise from the
// point behind the insect on the goal line; the goal at 'goal_dir' degrees from the insect.
Observation AroundInsect(double distance, double from_behind, double goal_dir = 0.0) {
  const Vec2 insect{1000, 800};
  const Vec2 goal = insect + 600.0 * UnitVector(goal_dir * kDeg);
  const Vec2 robot = insect + distance * UnitVector((goal_dir + 180.0 + from_behind) * kDeg);
  return {robot, insect, goal};
}

TEST(StateSpace, InsectGoalShapeHasNoGoalBearingDimension) {
  const StateSpace s(InsectGoal());  // default edges 10 25 45 90 135 deg: 11 angle bins
  EXPECT_EQ(s.theta_bins(), 1u);
  EXPECT_EQ(s.phi_bins(), 11u);
  EXPECT_EQ(s.size(), 5u * 11u);
  const StateSpace three(InsectGoal({20, 60, 120}));
  EXPECT_EQ(three.phi_bins(), 7u);
  for (std::uint32_t i = 0; i < three.size(); ++i) {
    const auto p = three.Decode(i);
    EXPECT_EQ(p.theta, 0u);
    EXPECT_EQ(p.distance * 7 + p.phi, i);
  }
}

TEST(StateSpace, InsectGoalRobotBehindOnTheGoalLineIsTheCentreBin) {
  const StateSpace s(InsectGoal({10, 25, 45, 90, 135}));
  for (const double goal_dir : {0.0, 37.0, 90.0, 200.0, 315.0}) {
    const auto p = s.Decode(s.Encode(AroundInsect(80, 0, goal_dir)));
    EXPECT_EQ(p.phi, 5u) << "behind the insect, goal at " << goal_dir << " deg";
    EXPECT_EQ(p.distance, 3u) << "80 mm: the 60-100 mm bin";
  }
  // Just inside and just outside the first edge, on either side.
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, 9.9))).phi, 5u);
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, -9.9))).phi, 5u);
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, 10.1))).phi, 6u);   // left of behind
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, -10.1))).phi, 4u);  // right of behind
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, 100))).phi, 9u);
  // In front of the insect, between it and the goal: the outermost bins.
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, 179))).phi, 10u);
  EXPECT_EQ(s.Decode(s.Encode(AroundInsect(80, -179))).phi, 0u);
}

TEST(StateSpace, InsectGoalMirrorImagesMapToMirroredBins) {
  const StateSpace s(InsectGoal());
  const std::uint32_t last = s.phi_bins() - 1;
  for (double a = 0.5; a < 180.0; a += 7.0) {
    for (const double goal_dir : {0.0, 123.0}) {
      const auto left = s.Decode(s.Encode(AroundInsect(120, a, goal_dir)));
      const auto right = s.Decode(s.Encode(AroundInsect(120, -a, goal_dir)));
      EXPECT_EQ(left.phi + right.phi, last) << a << " deg from behind";
      EXPECT_GE(left.phi, last / 2) << "counter-clockwise from behind is the upper half";
      EXPECT_EQ(left.distance, right.distance);
    }
  }
}

TEST(StateSpace, InsectGoalWithUniformEdgesIsTheGoalRelativePartition) {
  // Edges at 22.5, 67.5, 112.5, 157.5 deg give 45-degree sectors, the 8 goal-relative phi
  // bins (bin 4 = behind); every position lands in corresponding bins of the two frames.
  const StateSpace ig(InsectGoal({22.5, 67.5, 112.5, 157.5}));
  const StateSpace rel(Cfg(config::StateSpace::GOAL_RELATIVE));
  ASSERT_EQ(ig.phi_bins(), 9u);
  for (double a = -178.0; a < 180.0; a += 5.0) {
    const Observation o = AroundInsect(70, a, 20.0);
    const std::uint32_t rel_phi = rel.Decode(rel.Encode(o)).phi;
    const std::uint32_t ig_phi = ig.Decode(ig.Encode(o)).phi;
    // Goal-relative bin b is centred at b * 45 deg from the goal, so behind (180 deg) is bin 4
    // in both; INSECT_GOAL splits the front sector in two (bins 0 and 8), both goal-relative 0.
    EXPECT_EQ(ig_phi == 8 ? 0u : ig_phi, rel_phi) << a << " deg from behind";
  }
}

TEST(StateSpace, InsectGoalKeepsActionsGoalRelative) {
  const StateSpace ig(InsectGoal());
  const StateSpace rel(Cfg(config::StateSpace::GOAL_RELATIVE));
  const Observation o = AroundInsect(90, 30, 64.0);
  EXPECT_NEAR(ig.ReferenceAngle(o), rel.ReferenceAngle(o), 1e-12);
  EXPECT_NEAR(ig.ReferenceAngle(o), 64.0 * kDeg, 1e-9);
}

TEST(StateSpace, PhiCentreIsTheMiddleOfEachBin) {
  const StateSpace rel(Cfg(config::StateSpace::GOAL_RELATIVE));
  EXPECT_NEAR(rel.PhiCentre(2), 90 * kDeg, 1e-12);
  const StateSpace ig(InsectGoal({10, 30}));        // bins: [-180,-30) [-30,-10) [-10,10) ...
  EXPECT_NEAR(ig.PhiCentre(2), 180 * kDeg, 1e-12);  // behind
  EXPECT_NEAR(ig.PhiCentre(3), 200 * kDeg, 1e-12);  // 10..30 deg left of behind
  EXPECT_NEAR(ig.PhiCentre(1), 160 * kDeg, 1e-12);
  EXPECT_NEAR(ig.PhiCentre(4), 285 * kDeg, 1e-12);  // 30..180 deg left
  for (std::uint32_t j = 0; j < ig.phi_bins(); ++j) {
    // The centre encodes back into its own bin.
    const Observation o = AroundInsect(80, ig.PhiCentre(j) / kDeg - 180.0);
    EXPECT_EQ(ig.Decode(ig.Encode(o)).phi, j);
  }
  EXPECT_THROW((void)ig.PhiCentre(5), std::out_of_range);
}

TEST(StateSpace, InsectGoalRejectsBadEdges) {
  EXPECT_THROW(StateSpace(InsectGoal({30, 20})), std::invalid_argument);
  EXPECT_THROW(StateSpace(InsectGoal({10, 10})), std::invalid_argument);
  EXPECT_THROW(StateSpace(InsectGoal({0})), std::invalid_argument);
  EXPECT_THROW(StateSpace(InsectGoal({180})), std::invalid_argument);
  EXPECT_NO_THROW(StateSpace(InsectGoal({179.9})));
}

TEST(ActionSet, StepLongerThanTheLongestMoveIsRefused) {
  config::ActionSet c;
  c.set_step_mm(32.2);
  EXPECT_NO_THROW(ActionSet(c).CheckReachable(32.2013));
  EXPECT_NO_THROW(ActionSet(c).CheckReachable(32.2));
  c.set_step_mm(60);
  std::string what;
  try {
    ActionSet(c).CheckReachable(32.2013);
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  ASSERT_FALSE(what.empty()) << "a 60 mm step with a 32.2 mm longest move was accepted";
  for (const char* part : {"learning.actions.step_mm", "60", "32.2"}) {
    EXPECT_NE(what.find(part), std::string::npos) << part << " not in: " << what;
  }
}

TEST(ActionSet, CompassMovesFromTheReference) {
  config::ActionSet c;
  c.set_step_mm(30);
  const ActionSet a(c);
  EXPECT_EQ(a.size(), 8u);
  for (std::uint32_t k = 0; k < 8; ++k) {
    const Vec2 t = a.Target({100, 100}, k, 90 * kDeg);
    const double dir = Bearing({100, 100}, t);
    EXPECT_NEAR((t - Vec2{100, 100}).norm(), 30.0, 1e-9);
    EXPECT_NEAR(WrapPi(dir - (90 + 45.0 * k) * kDeg), 0.0, 1e-9) << k;
  }
  EXPECT_THROW((void)a.Target({0, 0}, 8, 0), std::out_of_range);
}

TEST(ActionSet, OptionalStay) {
  config::ActionSet c;
  c.set_include_stay(true);
  const ActionSet a(c);
  EXPECT_EQ(a.size(), 9u);
  EXPECT_TRUE(a.IsStay(8));
  EXPECT_FALSE(a.IsStay(0));
  EXPECT_EQ(a.Target({5, 6}, 8, 1.0), Vec2(5, 6));
}

}  // namespace
}  // namespace brids::agents

namespace brids::agents {
namespace {

// Issue 20: where the nearest teammate is relative to the insect.
config::StateSpace WithTeammate(std::uint32_t bearings, config::StateSpace::BearingFrame frame) {
  config::StateSpace c = Cfg(frame);
  c.set_teammate_bearings(bearings);
  c.set_teammate_radius_mm(200);
  return c;
}

TEST(StateSpaceTeammate, OffByDefaultTheThesisIndex) {
  const StateSpace s(Cfg(config::StateSpace::GOAL_RELATIVE));
  EXPECT_EQ(s.teammate_bins(), 1u);
  EXPECT_EQ(s.size(), 640u);
  Observation o{{-80, 0}, {0, 0}, {1000, 0}};
  const std::uint32_t alone = s.Encode(o);
  o.teammates = {{0, 100}};
  EXPECT_EQ(s.Encode(o), alone);  // without the dimension teammates change nothing
}

TEST(StateSpaceTeammate, HandWorkedBins) {
  // 4 teammate bearings: bins 1..4 = ahead (toward the goal), left, behind, right of the insect;
  // bin 0 = nobody within 200 mm of the insect. Insect (0,0), goal (1000,0), robot 80 mm behind:
  // distance bin 3, theta 0, phi 4 (180 deg of 8) -> thesis index (3*16+0)*8+4 = 388.
  const StateSpace s(WithTeammate(4, config::StateSpace::GOAL_RELATIVE));
  EXPECT_EQ(s.teammate_bins(), 5u);
  EXPECT_EQ(s.size(), 3200u);
  Observation o{{-80, 0}, {0, 0}, {1000, 0}};
  EXPECT_EQ(s.Encode(o), 388u * 5 + 0);  // no teammate
  o.teammates = {{0, 100}};              // 90 deg: left of the goal line
  EXPECT_EQ(s.Encode(o), 388u * 5 + 2);
  o.teammates = {{0, 250}};  // beyond the radius
  EXPECT_EQ(s.Encode(o), 388u * 5 + 0);
  o.teammates = {{0, 250}, {-120, 10}, {150, 0}};  // the nearest to the insect: (-120, 10), behind
  EXPECT_EQ(s.Encode(o), 388u * 5 + 3);
  const StateSpace::Parts p = s.Decode(388u * 5 + 3);
  EXPECT_EQ(p.distance, 3u);
  EXPECT_EQ(p.theta, 0u);
  EXPECT_EQ(p.phi, 4u);
  EXPECT_EQ(p.teammate, 3u);
}

TEST(StateSpaceTeammate, MeasuredFromTheGoalDirection) {
  // Goal straight up (+y): a teammate at -x of the insect is 90 deg counter-clockwise of the goal
  // direction, the same bin as (0, 100) with the goal at +x.
  const StateSpace s(WithTeammate(4, config::StateSpace::GOAL_RELATIVE));
  const Observation o{{0, -80}, {0, 0}, {0, 1000}, {{-100, 0}}};
  EXPECT_EQ(s.Encode(o) % 5, 2u);
  const StateSpace world(WithTeammate(4, config::StateSpace::WORLD));
  EXPECT_EQ(world.Encode(o) % 5, 3u);  // world frame: 180 deg
}

TEST(StateSpaceTeammate, EncodeDecodeRoundTripsEveryState) {
  const StateSpace s(WithTeammate(2, config::StateSpace::INSECT_GOAL));
  for (std::uint32_t i = 0; i < s.size(); ++i) {
    const StateSpace::Parts p = s.Decode(i);
    EXPECT_EQ(((p.distance * s.theta_bins() + p.theta) * s.phi_bins() + p.phi) * 3 + p.teammate, i);
  }
}

}  // namespace
}  // namespace brids::agents
