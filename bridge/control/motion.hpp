// Motion control of a real robot: target point -> wheel command with sim::GoToPoint on the
// tracked pose (brids_kinematics: no copy of the e-puck maths), the wheel limit, and a
// minimum clearance from the beetle; a pose tracker that bridges short tracking gaps with
// wheel odometry (sim::Odometry on the 16-bit step counters). Time is passed in (ns).
#pragma once

#include <cstdint>
#include <optional>

#include "bridge/protocol/codec.hpp"
#include "idl/config/bridge.pb.h"
#include "idl/config/world.pb.h"
#include "idl/core/geometry.hpp"
#include "simulator/kinematics/diff_drive.hpp"
#include "simulator/kinematics/odometry.hpp"

namespace brids::bridge {

struct MotionParams {
  sim::DiffDriveParams drive;  // max_steps_per_s = min(body limit, control wheel limit)
  double tolerance_mm = 5;
  double clearance_mm = 60;
  static MotionParams FromConfig(const config::RobotBody& body, const config::BridgeControl& c);
};

// 'target' moved out of the clearance disc around 'beetle' (radially from the beetle; a
// target on the beetle is pushed towards the robot). Unchanged without a beetle.
Vec2 ClearTarget(const Vec2& target, const Vec2& robot, const std::optional<Vec2>& beetle,
                 double clearance_mm);

// Wheel command toward 'target' (after ClearTarget). Inside the clearance disc the robot
// never moves closer to the beetle: a forward/backward component that would reduce the
// distance is removed (the robot turns in place). Non-finite input gives a stop.
WheelCommand ComputeWheels(const Pose2& robot, const Vec2& target,
                           const std::optional<Vec2>& beetle, const MotionParams& params);

class PoseTracker {
 public:
  PoseTracker(const sim::DiffDriveParams& params, std::int64_t gap_ns);
  // A tracked pose (camera) at 'now_ns': it replaces the estimate; odometry restarts from it.
  void Tracked(const Pose2& p, std::int64_t now_ns);
  // Raw step counters read at 'now_ns': integrate odometry from the last tracked pose.
  void Steps(std::uint16_t left, std::uint16_t right);
  // The estimate at 'now_ns', or none when there never was a tracked pose or the last one is
  // older than the gap (odometry alone is not trusted longer).
  [[nodiscard]] std::optional<Pose2> Estimate(std::int64_t now_ns) const;
  [[nodiscard]] bool odometry_active() const { return odometry_steps_ > 0; }

 private:
  sim::Odometry odometry_;
  std::int64_t gap_ns_;
  std::int64_t last_tracked_ns_ = -1;
  std::uint64_t odometry_steps_ = 0;  // samples integrated since the last tracked pose
};

}  // namespace brids::bridge
