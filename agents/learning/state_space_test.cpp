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
