#include "simulator/kinematics/diff_drive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "idl/core/random_stream.hpp"

namespace brids::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(DiffDriveParams, EpuckFigures) {
  const DiffDriveParams p = DiffDriveParams::FromConfig(config::RobotBody());
  // One revolution moves the wheel rim 2*pi*20.5 mm over 1000 steps.
  EXPECT_NEAR(p.mm_per_step(), 2.0 * kPi * 20.5 / 1000.0, 1e-12);
  EXPECT_NEAR(p.max_speed_mm_s(), 128.8, 0.05);
}

TEST(DiffDriveParams, RejectsNonPositive) {
  config::RobotBody body;
  body.set_axle_mm(0);
  EXPECT_THROW(DiffDriveParams::FromConfig(body), std::invalid_argument);
  body.set_axle_mm(std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(DiffDriveParams::FromConfig(body), std::invalid_argument);
}

TEST(IntegrateWheels, StraightLine) {
  const DiffDriveParams p;
  const Pose2 start{{100, 200}, 0.7};
  const Pose2 end = IntegrateWheels(start, {500, 500}, 2.0, p);
  const double dist = 1000 * p.mm_per_step();
  EXPECT_NEAR(end.position.x(), 100 + dist * std::cos(0.7), 1e-9);
  EXPECT_NEAR(end.position.y(), 200 + dist * std::sin(0.7), 1e-9);
  EXPECT_NEAR(end.theta, 0.7, 1e-12);
}

TEST(IntegrateWheels, InPlaceTurn) {
  const DiffDriveParams p;
  const Pose2 start{{10, -5}, 0.2};
  const Pose2 end = IntegrateWheels(start, {-300, 300}, 1.0, p);
  EXPECT_NEAR(end.position.x(), 10, 1e-12);
  EXPECT_NEAR(end.position.y(), -5, 1e-12);
  const double expected = 0.2 + 2 * 300 * p.mm_per_step() / p.axle_mm;
  EXPECT_NEAR(WrapPi(end.theta - expected), 0.0, 1e-12);
}

TEST(IntegrateWheels, ArcMatchesClosedForm) {
  const DiffDriveParams p;
  const double vl = 300 * p.mm_per_step();
  const double vr = 700 * p.mm_per_step();
  const double radius = 0.5 * p.axle_mm * (vr + vl) / (vr - vl);
  const double omega = (vr - vl) / p.axle_mm;
  const Pose2 start{{500, 400}, 1.1};
  // Centre of rotation is to the robot's left.
  const Vec2 centre = start.position + radius * Vec2(-std::sin(1.1), std::cos(1.1));
  for (double dt : {0.1, 0.5, 1.0, 3.0}) {
    const Pose2 end = IntegrateWheels(start, {300, 700}, dt, p);
    EXPECT_NEAR((end.position - centre).norm(), radius, 1e-9) << "dt " << dt;
    const double th = 1.1 + omega * dt;
    const Vec2 expected = centre + radius * Vec2(std::sin(th), -std::cos(th));
    EXPECT_NEAR((end.position - expected).norm(), 0.0, 1e-9) << "dt " << dt;
    EXPECT_NEAR(WrapPi(end.theta - th), 0.0, 1e-12);
  }
}

TEST(IntegrateWheels, SmallTurnIsContinuousWithStraight) {
  const DiffDriveParams p;
  const Pose2 a = IntegrateWheels({{0, 0}, 0}, {500, 500}, 1.0, p);
  const Pose2 b = IntegrateWheels({{0, 0}, 0}, {500, 500.000001}, 1.0, p);
  EXPECT_NEAR((a.position - b.position).norm(), 0.0, 1e-6);
}

TEST(IntegrateWheels, ClampsToWheelLimit) {
  const DiffDriveParams p;
  const Pose2 start{{0, 0}, 0};
  const Pose2 fast = IntegrateWheels(start, {5000, 5000}, 1.0, p);
  EXPECT_NEAR(fast.position.x(), p.max_speed_mm_s(), 1e-9);
  const Pose2 back = IntegrateWheels(start, {-5000, -1e9}, 1.0, p);
  EXPECT_NEAR(back.position.x(), -p.max_speed_mm_s(), 1e-9);
  // One wheel clamped, the other not: the same as giving the limit explicitly.
  const Pose2 mixed = IntegrateWheels(start, {2000, 400}, 1.0, p);
  const Pose2 limit = IntegrateWheels(start, {1000, 400}, 1.0, p);
  EXPECT_NEAR((mixed.position - limit.position).norm(), 0.0, 1e-12);
  const Pose2 nan = IntegrateWheels(start, {std::numeric_limits<double>::quiet_NaN(), 0}, 1.0, p);
  EXPECT_TRUE(IsFinite(nan.position));
}

TEST(GoToPoint, ZeroWithinToleranceAndForBadTarget) {
  const DiffDriveParams p;
  const WheelSpeeds w = GoToPoint({{100, 100}, 0}, {101, 101}, p, 2.0);
  EXPECT_EQ(w.left_steps_s, 0.0);
  EXPECT_EQ(w.right_steps_s, 0.0);
  const WheelSpeeds n = GoToPoint({{0, 0}, 0}, {std::numeric_limits<double>::quiet_NaN(), 0}, p);
  EXPECT_EQ(n.left_steps_s, 0.0);
  EXPECT_EQ(n.right_steps_s, 0.0);
}

TEST(GoToPoint, TurnsTowardTarget) {
  const DiffDriveParams p;
  // Target to the left: right wheel faster.
  const WheelSpeeds left = GoToPoint({{0, 0}, 0}, {100, 100}, p);
  EXPECT_GT(left.right_steps_s, left.left_steps_s);
  // Target behind: turn in place (wheels opposite).
  const WheelSpeeds behind = GoToPoint({{0, 0}, 0}, {-100, -1}, p);
  EXPECT_NEAR(behind.left_steps_s + behind.right_steps_s, 0.0, 1e-9);
}

TEST(GoToPoint, ConvergesWhenIntegratedWithinLimits) {
  const DiffDriveParams p;
  RandomStream rng(7, "gotopoint_test", 0);
  for (int trial = 0; trial < 50; ++trial) {
    Pose2 pose{{rng.Uniform(0, 1000), rng.Uniform(0, 1000)}, rng.Uniform(0, kTwoPi)};
    const Vec2 target{rng.Uniform(0, 1000), rng.Uniform(0, 1000)};
    const double dt = 0.02;
    // Straight-line time at full speed plus time for a half turn and the final approach.
    const double budget = (target - pose.position).norm() / p.max_speed_mm_s() + 3.0;
    double t = 0;
    for (; t < budget && (target - pose.position).norm() > 2.0; t += dt) {
      const WheelSpeeds w = GoToPoint(pose, target, p, 2.0);
      ASSERT_LE(std::abs(w.left_steps_s), p.max_steps_per_s + 1e-9);
      ASSERT_LE(std::abs(w.right_steps_s), p.max_steps_per_s + 1e-9);
      pose = IntegrateWheels(pose, w, dt, p);
    }
    EXPECT_LE((target - pose.position).norm(), 2.5) << "trial " << trial;
  }
}

}  // namespace
}  // namespace brids::sim
