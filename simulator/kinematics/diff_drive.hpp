// Differential-drive kinematics of the e-puck: the one place for e-puck motion maths
// (the simulator, the bridge's odometry and the e-puck emulator all use it).
//
// Conventions: world frame of idl/core/geometry.hpp (mm, rad CCW from +x); a pose's theta
// is the robot's forward direction; positive wheel steps drive the robot forward.
#pragma once

#include "idl/config/world.pb.h"
#include "idl/core/geometry.hpp"

namespace brids::sim {

struct DiffDriveParams {
  double wheel_radius_mm = 20.5;
  double axle_mm = 53;  // distance between the wheel contact points
  double steps_per_rev = 1000;
  double max_steps_per_s = 1000;  // wheel speed limit (each wheel)
  // GoToPoint gains (continuous time): forward speed = distance_gain * distance (capped by
  // the wheel limit), turn rate = heading_gain * heading error.
  double distance_gain_per_s = 10.0;
  double heading_gain_per_s = 8.0;

  // From the configured body; throws std::invalid_argument if a value is not finite and > 0.
  static DiffDriveParams FromConfig(const config::RobotBody& body);
  // Wheel travel per motor step, mm (2*pi*r / steps_per_rev; 0.1288 mm for the e-puck).
  [[nodiscard]] double mm_per_step() const;
  // Forward speed with both wheels at the limit, mm/s (~128.8 mm/s for the e-puck).
  [[nodiscard]] double max_speed_mm_s() const;
};

struct WheelSpeeds {
  double left_steps_s = 0;
  double right_steps_s = 0;
};

// Moves 'p' by the wheel travels 'left_mm' and 'right_mm' along the exact arc (constant
// wheel speeds over the interval). Result theta in [0, 2*pi).
Pose2 IntegrateWheelTravel(const Pose2& p, double left_mm, double right_mm, double axle_mm);

// Exact arc integration of constant wheel speeds over 'dt_s' seconds (each speed is clamped
// to +-max_steps_per_s first; a non-finite speed counts as 0). Result theta in [0, 2*pi).
Pose2 IntegrateWheels(const Pose2& p, WheelSpeeds w, double dt_s, const DiffDriveParams& params);

// Go-to-point controller: wheel speeds that turn toward 'target' and drive to it, respecting
// the wheel limit (the ratio of the two wheels is kept when scaling down); zero within
// 'tolerance_mm' of the target or for a non-finite target. With the heading error beyond
// 90 degrees the robot turns in place.
WheelSpeeds GoToPoint(const Pose2& p, const Vec2& target, const DiffDriveParams& params,
                      double tolerance_mm = 2.0);

}  // namespace brids::sim
