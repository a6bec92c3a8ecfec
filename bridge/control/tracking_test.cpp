// MotionAgreement and Geofence, with hand-worked numbers. The default body: wheel radius
// 20.5 mm, 1000 steps/rev, so one step is 2*pi*20.5/1000 = 0.1288053 mm; axle 53 mm.
#include "bridge/control/tracking.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "bridge/control/geofence.hpp"
#include "bridge/control/motion.hpp"
#include "idl/config/config_loader.hpp"

namespace brids::bridge {
namespace {

constexpr std::int64_t kMs = 1'000'000;
using Change = MotionAgreement::Change;

sim::DiffDriveParams Drive() { return sim::DiffDriveParams::FromConfig(config::RobotBody{}); }

// A 1 s window, 40 mm limit (the defaults).
MotionAgreement Agreement() {
  return MotionAgreement(Drive(), AgreementParams::FromConfig(config::BridgeTracking{}));
}

TEST(MotionAgreement, DefaultsAreOneSecondAndFortyMillimetres) {
  const AgreementParams p = AgreementParams::FromConfig(config::BridgeTracking{});
  EXPECT_EQ(p.window_ns, 1000 * kMs);
  EXPECT_EQ(p.max_disagreement_mm, 40);
}

// Both wheels +10 steps every 20 ms (1.288 mm per sample, 64.4 mm/s); the tracked pose follows
// for 10 samples (12.88 mm) and then freezes. From sample k on the odometry has moved
// k * 1.288 mm and the tracked pose 12.88 mm: 40 mm apart once (k - 10) * 1.288053 > 40,
// k > 41.05: the disagreement is found at sample 42, not before.
TEST(MotionAgreement, FrozenPosesDisagreeExactlyWhenTheGapPassesTheLimit) {
  const double mm = Drive().mm_per_step();
  ASSERT_NEAR(mm, 0.1288053, 1e-7);
  MotionAgreement a = Agreement();
  for (int k = 0; k <= 60; ++k) {
    const auto steps = static_cast<std::uint16_t>(65000 + 10 * k);  // wraps at k = 54
    a.Steps(steps, steps, 20 * k * kMs);
    const double x = 100 + 10 * std::min(k, 10) * mm;
    a.Tracked(Pose2{{x, 200}, 0}, 20 * k * kMs);
    const Change c = a.Update(true);
    if (k < 42) {
      ASSERT_EQ(c, Change::kNone) << "sample " << k << ": " << a.last().error_mm << " mm";
      continue;
    }
    ASSERT_EQ(c, Change::kDisagrees) << "sample " << k;
    EXPECT_TRUE(a.disagrees());
    EXPECT_NEAR(a.last().error_mm, 32 * 10 * mm, 1e-6);    // 41.2 mm
    EXPECT_NEAR(a.last().tracked_mm, 10 * 10 * mm, 1e-6);  // 12.9 mm
    EXPECT_NEAR(a.last().odometry_mm, 42 * 10 * mm, 1e-6);
    EXPECT_NEAR(a.last().seconds(), 0.84, 1e-9);
    break;
  }
  ASSERT_TRUE(a.disagrees());
  // Stopped (the wheels stand at sample 42), the pose still frozen: no change, whatever the
  // caller says about driving.
  for (int k = 43; k < 60; ++k) {
    a.Steps(65420 % 65536, 65420 % 65536, 20 * k * kMs);
    a.Tracked(Pose2{{100 + 100 * mm, 200}, 0}, 20 * k * kMs);
    ASSERT_EQ(a.Update(k % 2 == 0), Change::kNone);
  }
  // A pose 25 mm from where the wheels say the robot is: more than half the limit, still off.
  a.Tracked(Pose2{{100 + 420 * mm - 25, 200}, 0}, 60 * 20 * kMs);
  a.Steps(65420 % 65536, 65420 % 65536, 60 * 20 * kMs);
  EXPECT_EQ(a.Update(false), Change::kNone);
  EXPECT_NEAR(a.last().error_mm, 25, 1e-6);
  // The tracked pose is where odometry puts it (within half the limit): agrees again.
  a.Tracked(Pose2{{100 + 420 * mm - 19, 200}, 0}, 61 * 20 * kMs);
  a.Steps(65420 % 65536, 65420 % 65536, 61 * 20 * kMs);
  EXPECT_EQ(a.Update(false), Change::kAgreesAgain);
  EXPECT_FALSE(a.disagrees());
  EXPECT_NEAR(a.last().error_mm, 19, 1e-6);
}

// Turning in place (left -10, right +10 steps a sample): each sample turns 2 * 1.288 / 53 rad,
// 1.288 mm of wheel travel. The tracked heading never changes: 40 mm of wheel travel apart at
// sample 32 (31 * 1.288 = 39.9, 32 * 1.288 = 41.2).
TEST(MotionAgreement, AFrozenHeadingWhileTurningCountsAsWheelTravel) {
  const double mm = Drive().mm_per_step();
  MotionAgreement a = Agreement();
  int found = -1;
  for (int k = 0; k <= 40 && found < 0; ++k) {
    a.Steps(static_cast<std::uint16_t>(-10 * k), static_cast<std::uint16_t>(10 * k), 20 * k * kMs);
    a.Tracked(Pose2{{500, 500}, 3.1}, 20 * k * kMs);  // near pi: the unwrapping is exercised
    if (a.Update(true) == Change::kDisagrees) found = k;
  }
  EXPECT_EQ(found, 32);
  EXPECT_NEAR(a.last().error_mm, 32 * 10 * mm, 1e-6);
  EXPECT_NEAR(a.last().odometry_mm, 0, 1e-9);
}

// The tracked heading is pi/2 (odometry's own frame starts at 0); the robot drives straight
// for 5 s (beyond the window: the window slides) with +-3 mm of tracking noise and 3 % wheel
// slip: they agree. A pose stream of another robot driving the other way at the same speed
// disagrees once 2 * 1.288 mm a sample adds up to more than 40 mm: 16 samples (41.2 mm).
TEST(MotionAgreement, TheOdometryFrameIsTurnedOntoTheTrackedOne) {
  const double mm = Drive().mm_per_step();
  MotionAgreement a = Agreement();
  for (int k = 0; k <= 250; ++k) {
    const auto steps = static_cast<std::uint16_t>(10 * k);
    a.Steps(steps, steps, 20 * k * kMs);
    const double noise = (k % 2 == 0 ? 3.0 : -3.0);
    a.Tracked(Pose2{{300 + noise, 300 + 0.97 * 10 * k * mm}, 1.5707963}, 20 * k * kMs);
    ASSERT_EQ(a.Update(true), Change::kNone) << "sample " << k << ": " << a.last().error_mm;
  }
  EXPECT_NEAR(a.last().seconds(), 1.0, 1e-9);  // the window slid
  EXPECT_LT(a.last().error_mm, 10.0);
  MotionAgreement b = Agreement();
  int found = -1;
  for (int k = 0; k <= 30 && found < 0; ++k) {
    const auto steps = static_cast<std::uint16_t>(10 * k);
    b.Steps(steps, steps, 20 * k * kMs);
    b.Tracked(Pose2{{300, 600 - 10 * k * mm}, 1.5707963}, 20 * k * kMs);  // drives -y
    if (b.Update(true) == Change::kDisagrees) found = k;
  }
  EXPECT_EQ(found, 16);
}

// Not driven (wheels commanded to zero): a robot moved by hand is not judged, and when it is
// driven again the comparison starts from its latest pose.
TEST(MotionAgreement, MotionIsNotJudgedWhileTheWheelsStandAndTheClearRestarts) {
  MotionAgreement a = Agreement();
  for (int k = 0; k <= 20; ++k) {
    a.Steps(0, 0, 20 * k * kMs);
    a.Tracked(Pose2{{100 + 10.0 * k, 100}, 0}, 20 * k * kMs);  // carried 200 mm
    ASSERT_EQ(a.Update(false), Change::kNone);
  }
  EXPECT_EQ(a.last().error_mm, 0);
  ASSERT_EQ(a.Update(true), Change::kNone);  // starts being driven at (300, 100)
  a.Steps(100, 100, 21 * 20 * kMs);
  a.Tracked(Pose2{{300 + 100 * Drive().mm_per_step(), 100}, 0}, 21 * 20 * kMs);
  EXPECT_EQ(a.Update(true), Change::kNone);
  EXPECT_NEAR(a.last().error_mm, 0, 1e-9);
  // A pose 50 mm off while driven: disagrees; the operator's clear restarts from it.
  a.Steps(100, 100, 22 * 20 * kMs);
  a.Tracked(Pose2{{350 + 100 * Drive().mm_per_step(), 100}, 0}, 22 * 20 * kMs);
  EXPECT_EQ(a.Update(true), Change::kDisagrees);
  a.Clear();
  EXPECT_FALSE(a.disagrees());
  EXPECT_EQ(a.Update(true), Change::kNone);
  a.Steps(110, 110, 23 * 20 * kMs);
  a.Tracked(Pose2{{350 + 110 * Drive().mm_per_step(), 100}, 0}, 23 * 20 * kMs);
  EXPECT_EQ(a.Update(true), Change::kNone);
  EXPECT_NEAR(a.last().error_mm, 0, 1e-9);
}

// A pose captured after the last step sample waits for odometry to cover it; a pose older
// than the latest is ignored.
TEST(MotionAgreement, OnlyPosesOdometryCoversAreCompared) {
  const double mm = Drive().mm_per_step();
  MotionAgreement a = Agreement();
  a.Steps(0, 0, 0);
  a.Tracked(Pose2{{100, 100}, 0}, 0);
  ASSERT_EQ(a.Update(true), Change::kNone);
  a.Tracked(Pose2{{100 + 500 * mm, 100}, 0}, 100 * kMs);  // no steps up to 100 ms yet
  EXPECT_EQ(a.Update(true), Change::kNone);
  EXPECT_EQ(a.last().error_mm, 0);
  a.Tracked(Pose2{{0, 0}, 0}, 50 * kMs);  // out of order: ignored
  a.Steps(1000, 1000, 200 * kMs);         // 100 ms: 500 steps by interpolation
  EXPECT_EQ(a.Update(true), Change::kNone);
  EXPECT_NEAR(a.last().error_mm, 0, 1e-9);
  EXPECT_NEAR(a.last().odometry_mm, 500 * mm, 1e-9);
}

TEST(Geofence, TheArenaInsetByRadiusAndMarginClampsTargets) {
  const config::World world;  // 2200 x 1800 mm, robot radius 35 mm
  const Geofence f = Geofence::FromConfig(world, 50);
  EXPECT_EQ(f.Describe(), "x 85..2115, y 85..1715 mm");
  // The targets an agent sent (issue 15): onto the fence.
  EXPECT_EQ(f.Clamp(Vec2(124, 3)), Vec2(124, 85));
  EXPECT_EQ(f.Clamp(Vec2(109, -55)), Vec2(109, 85));
  EXPECT_EQ(f.Clamp(Vec2(3000, 2000)), Vec2(2115, 1715));
  EXPECT_EQ(f.Clamp(Vec2(500, 600)), Vec2(500, 600));
  EXPECT_TRUE(f.Contains(Vec2(85, 1715)));
  EXPECT_FALSE(f.Contains(Vec2(84.9, 500)));
  EXPECT_EQ(f.Inward(Vec2(50, 40)), Vec2(35, 45));
  EXPECT_EQ(f.Inward(Vec2(500, 600)), Vec2(0, 0));
  const Geofence in = f.Inset(5);
  EXPECT_EQ(in.Describe(), "x 90..2110, y 90..1710 mm");
  EXPECT_EQ(in.Clamp(Vec2(124, 3)), Vec2(124, 90));
  EXPECT_EQ(Geofence(Vec2(0, 0), Vec2(100, 8)).Inset(5).Describe(), "x 5..95, y 4..4 mm");
  config::World small;
  small.mutable_arena()->set_height_mm(200);
  EXPECT_THROW(Geofence::FromConfig(small, 70), config::ConfigError);  // 2 * 105 > 200
  EXPECT_NO_THROW(Geofence::FromConfig(small, 65));                    // 2 * 100 = 200
}

// Outside the fence the wheels only turn, or carry the robot back in: never further out
// along either axis.
TEST(Geofence, OutsideItARobotOnlyTurnsOrMovesBackIn) {
  config::RobotBody body;
  const MotionParams p = MotionParams::FromConfig(body, config::BridgeControl{});
  const Geofence f = Geofence::FromConfig(config::World{}, 50);
  // At x = 50 (35 mm out) facing the wall, a target beyond the wall: no motion at all.
  const WheelCommand out =
      ComputeWheels(Pose2{{50, 500}, M_PI}, Vec2(-100, 500), std::nullopt, p, &f);
  EXPECT_EQ(out, WheelCommand{});
  // Without the fence it would drive into the wall.
  const WheelCommand unfenced =
      ComputeWheels(Pose2{{50, 500}, M_PI}, Vec2(-100, 500), std::nullopt, p);
  EXPECT_EQ(unfenced, (WheelCommand{800, 800}));
  // Facing inward toward an inside target: full speed back in.
  EXPECT_EQ(ComputeWheels(Pose2{{50, 500}, 0}, Vec2(400, 500), std::nullopt, p, &f),
            (WheelCommand{800, 800}));
  // In the corner (50, 50), heading 100 degrees toward (40, 1000): in along y but out along x:
  // it turns in place only.
  const WheelCommand corner =
      ComputeWheels(Pose2{{50, 50}, 100 * M_PI / 180}, Vec2(40, 1000), std::nullopt, p, &f);
  EXPECT_EQ(corner.left + corner.right, 0);
  EXPECT_NE(corner.left, 0);
  // Inside, the fence changes nothing.
  EXPECT_EQ(ComputeWheels(Pose2{{500, 500}, M_PI}, Vec2(100, 500), std::nullopt, p, &f),
            ComputeWheels(Pose2{{500, 500}, M_PI}, Vec2(100, 500), std::nullopt, p));
}

}  // namespace
}  // namespace brids::bridge
