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
  t.Steps(65000, 65000, 10 * kMs);  // reference (near the wrap)
  t.Steps(464, 464, 20 * kMs);      // +1000 steps each, across the wrap = 128.8 mm forward
  const auto e = t.Estimate(200 * kMs);
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->position.x(), 100 + p.drive.mm_per_step() * 1000, 1e-6);
  EXPECT_TRUE(t.odometry_active());
  EXPECT_FALSE(t.Estimate(300 * kMs + 1));
}

// A pose arrives 90 ms after its capture while the robot drives straight on (10 steps per
// 20 ms sample, both wheels): the estimate is the pose carried forward by the steps since the
// capture (interpolated between the samples around it), not the robot where it was.
TEST(PoseTracker, ALatePoseIsCarriedForwardFromItsCaptureTime) {
  const MotionParams p = Params();
  PoseTracker t(p.drive, 300 * kMs);
  const double mm = p.drive.mm_per_step();
  t.Tracked(Pose2{{100, 100}, 0}, 0);
  for (int k = 0; k <= 10; ++k) {
    const auto steps = static_cast<std::uint16_t>(65500 + 10 * k);  // wraps at k = 4
    t.Steps(steps, steps, 20 * k * kMs);
  }
  ASSERT_NEAR(t.Estimate(200 * kMs)->position.x(), 100 + 100 * mm, 1e-6);
  // Captured at 110 ms (55 steps from the start), arriving at 200 ms (100 steps): 45 more.
  t.Tracked(Pose2{{300, 100}, 0}, 110 * kMs);
  const auto e = t.Estimate(200 * kMs);
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->position.x(), 300 + 45 * mm, 1e-6);
  EXPECT_NEAR(e->position.y(), 100, 1e-9);
  EXPECT_TRUE(t.odometry_active());
  // Later samples go on from there; a pose captured at its arrival is taken as it is.
  t.Steps(65610 - 65536, 65610 - 65536, 220 * kMs);
  EXPECT_NEAR(t.Estimate(220 * kMs)->position.x(), 300 + 55 * mm, 1e-6);
  t.Tracked(Pose2{{400, 100}, 0}, 220 * kMs);
  EXPECT_NEAR(t.Estimate(220 * kMs)->position.x(), 400, 1e-9);
  EXPECT_FALSE(t.odometry_active());
  // The trust in odometry runs from the capture: a pose captured 300 ms ago is too old.
  t.Tracked(Pose2{{400, 100}, 0}, 100 * kMs);
  EXPECT_TRUE(t.Estimate(400 * kMs));
  EXPECT_FALSE(t.Estimate(400 * kMs + 1));
}

// A pose captured before every kept sample: the next sample is its reference (the motion in
// between is unknown), as for the first pose.
TEST(PoseTracker, APoseOlderThanTheStepHistoryStartsFromTheNextSample) {
  const MotionParams p = Params();
  PoseTracker t(p.drive, 100 * kMs);
  t.Steps(0, 0, 0);
  t.Steps(30, 30, 150 * kMs);  // the sample at 0 is older than the gap: dropped
  t.Tracked(Pose2{{100, 100}, 0}, 60 * kMs);
  EXPECT_NEAR(t.Estimate(150 * kMs)->position.x(), 100, 1e-9);
  t.Steps(40, 40, 155 * kMs);  // the reference
  t.Steps(50, 50, 160 * kMs);
  EXPECT_NEAR(t.Estimate(160 * kMs)->position.x(), 100 + 10 * p.drive.mm_per_step(), 1e-6);
}

}  // namespace
}  // namespace brids::bridge
