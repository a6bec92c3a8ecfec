#include <gtest/gtest.h>

#include "bridge/control/motion.hpp"
#include "bridge/control/safety.hpp"

namespace brids::bridge {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(Watchdog, StopsExactlyAfterTheTimeoutForCommandsAndPoses) {
  Watchdog w(300 * kMs);
  EXPECT_EQ(w.Check(0), StopReason::kNoCommand);
  w.CommandReceived(0);
  EXPECT_EQ(w.Check(0), StopReason::kNoPose);
  w.PoseReceived(10 * kMs);
  EXPECT_EQ(w.Check(300 * kMs), StopReason::kNone);
  EXPECT_EQ(w.Check(300 * kMs + 1), StopReason::kNoCommand);
  w.CommandReceived(300 * kMs);
  EXPECT_EQ(w.Check(310 * kMs), StopReason::kNone);
  EXPECT_EQ(w.Check(310 * kMs + 1), StopReason::kNoPose);
}

MotionParams Params() {
  config::RobotBody body;
  config::BridgeControl c;
  return MotionParams::FromConfig(body, c);
}

TEST(Motion, RespectsTheWheelLimitAndStopsAtTheTarget) {
  const MotionParams p = Params();
  const WheelCommand far = ComputeWheels(Pose2{{0, 0}, 0}, Vec2(1000, 0), std::nullopt, p);
  EXPECT_EQ(far.left, 800);
  EXPECT_EQ(far.right, 800);
  const WheelCommand near = ComputeWheels(Pose2{{0, 0}, 0}, Vec2(3, 0), std::nullopt, p);
  EXPECT_EQ(near, WheelCommand{});
  const WheelCommand nan = ComputeWheels(Pose2{{0, 0}, 0}, Vec2(NAN, 0), std::nullopt, p);
  EXPECT_EQ(nan, WheelCommand{});
}

TEST(Motion, KeepsClearanceFromTheBeetle) {
  const MotionParams p = Params();
  const Vec2 beetle(100, 0);
  const Vec2 t = ClearTarget(Vec2(110, 0), Vec2(0, 0), beetle, p.clearance_mm);
  EXPECT_NEAR((t - beetle).norm(), p.clearance_mm, 1e-9);
  EXPECT_NEAR(t.x(), 160, 1e-9);
  // Inside the disc, heading at the beetle: the command never closes in (turns in place).
  const Pose2 robot{{60, 0}, 0};
  const WheelCommand c = ComputeWheels(robot, Vec2(200, 0), beetle, p);
  EXPECT_EQ(c.left + c.right, 0);
  // Simulate: the distance to the beetle never drops below where it started.
  Pose2 pose{{50, 5}, 0.2};
  const double start = (pose.position - beetle).norm();
  for (int i = 0; i < 400; ++i) {
    const WheelCommand w = ComputeWheels(pose, Vec2(150, 0), beetle, p);
    pose = sim::IntegrateWheels(pose, {double(w.left), double(w.right)}, 0.02, p.drive);
    ASSERT_GE((pose.position - beetle).norm(), start - 1.0) << "step " << i;
  }
}

TEST(PoseTracker, OdometryFillsShortGapsOnly) {
  const MotionParams p = Params();
  PoseTracker t(p.drive, 300 * kMs);
  EXPECT_FALSE(t.Estimate(0));
  t.Tracked(Pose2{{100, 100}, 0}, 0);
  t.Steps(65000, 65000);  // reference (near the wrap)
  t.Steps(464, 464);      // +1000 steps each, across the wrap = 128.8 mm forward
  const auto e = t.Estimate(200 * kMs);
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->position.x(), 100 + p.drive.mm_per_step() * 1000, 1e-6);
  EXPECT_TRUE(t.odometry_active());
  EXPECT_FALSE(t.Estimate(300 * kMs + 1));
}

}  // namespace
}  // namespace brids::bridge
