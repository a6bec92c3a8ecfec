#include "simulator/kinematics/odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

namespace brids::sim {
namespace {

TEST(Odometry, FirstSampleOnlySetsReference) {
  const DiffDriveParams p;
  Odometry odo(p, {{50, 60}, 1.0});
  const Pose2 first = odo.Update(12345, 54321);
  EXPECT_EQ(first.position, Vec2(50, 60));
  EXPECT_EQ(first.theta, 1.0);
}

TEST(Odometry, ForwardAcrossWrap) {
  const DiffDriveParams p;
  Odometry odo(p, {{0, 0}, 0});
  odo.Update(65530, 65530);
  const Pose2 pose = odo.Update(4, 4);  // +10 steps each through the wrap
  EXPECT_NEAR(pose.position.x(), 10 * p.mm_per_step(), 1e-12);
  EXPECT_NEAR(pose.position.y(), 0, 1e-12);
}

TEST(Odometry, BackwardAcrossWrap) {
  const DiffDriveParams p;
  Odometry odo(p, {{0, 0}, 0});
  odo.Update(3, 3);
  const Pose2 pose = odo.Update(65533, 65533);  // -6 steps each through the wrap
  EXPECT_NEAR(pose.position.x(), -6 * p.mm_per_step(), 1e-12);
}

TEST(Odometry, MatchesIntegrateWheelsOverManySamples) {
  // Constant wheel speeds sampled at 10 Hz for long enough to wrap the counters several
  // times; the odometry must follow the exact arc integration.
  const DiffDriveParams p;
  const Pose2 start{{300, 300}, 0.3};
  Odometry odo(p, start);
  const int left_rate = 700;    // steps per sample
  const int right_rate = -400;  // runs backward: wraps downward
  std::uint32_t left = 65000;
  std::uint32_t right = 100;
  odo.Update(static_cast<std::uint16_t>(left), static_cast<std::uint16_t>(right));
  Pose2 expected = start;
  for (int k = 0; k < 400; ++k) {
    left += static_cast<std::uint32_t>(left_rate);
    right += static_cast<std::uint32_t>(right_rate);
    const Pose2 got =
        odo.Update(static_cast<std::uint16_t>(left), static_cast<std::uint16_t>(right));
    expected = IntegrateWheelTravel(expected, left_rate * p.mm_per_step(),
                                    right_rate * p.mm_per_step(), p.axle_mm);
    ASSERT_NEAR((got.position - expected.position).norm(), 0.0, 1e-9) << "sample " << k;
  }
  EXPECT_NEAR((odo.pose().position - expected.position).norm(), 0.0, 1e-9);
}

TEST(Odometry, ResetSetsPoseAndNewReference) {
  const DiffDriveParams p;
  Odometry odo(p, {{0, 0}, 0});
  odo.Update(0, 0);
  odo.Update(100, 100);
  odo.Reset({{5, 5}, 0});
  EXPECT_EQ(odo.Update(40000, 40000).position, Vec2(5, 5));  // reference only
  EXPECT_NEAR(odo.Update(40010, 40010).position.x(), 5 + 10 * p.mm_per_step(), 1e-12);
}

}  // namespace
}  // namespace brids::sim
