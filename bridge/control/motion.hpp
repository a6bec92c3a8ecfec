// Motion control of a real robot: target point -> wheel command with sim::GoToPoint on the
// tracked pose (brids_kinematics: no copy of the e-puck maths), the wheel limit, and a
// minimum clearance from the beetle; a pose tracker that bridges short tracking gaps and the
// tracking latency with wheel odometry (sim::Odometry on the 16-bit step counters). Time is passed
// in (ns).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

#include "bridge/control/geofence.hpp"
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
// never moves closer to the beetle, and outside 'fence' (when given) it never moves further
// out: a forward/backward component that would is removed (the robot turns in place). Non-finite
// input gives a stop.
WheelCommand ComputeWheels(const Pose2& robot, const Vec2& target,
                           const std::optional<Vec2>& beetle, const MotionParams& params,
                           const Geofence* fence = nullptr);

// The robot's pose for control: the latest tracked pose carried forward by wheel odometry.
// A tracked pose is late (camera, tracker, DDS: tens of ms, more on a loaded machine), and the
// robot drove on meanwhile; restarting odometry from it at its arrival would put the robot back
// where it was and let the controller drive it past its target by the latency's travel. So the
// step samples of the last gap are kept, and a pose restarts odometry at its capture time: the
// steps sampled since then are integrated again.
class PoseTracker {
 public:
  PoseTracker(const sim::DiffDriveParams& params, std::int64_t gap_ns);
  // A tracked pose captured at 'captured_ns' (<= the time it arrived; pass the arrival time
  // when the capture time is unknown): it replaces the estimate, odometry restarts from it at
  // the step counters of its capture (interpolated between the samples around it) and
  // integrates the samples after it.
  void Tracked(const Pose2& p, std::int64_t captured_ns);
  // Raw step counters sampled at 'sampled_ns' (non-decreasing): integrated from the last
  // tracked pose, and kept for poses captured before them that arrive later.
  void Steps(std::uint16_t left, std::uint16_t right, std::int64_t sampled_ns);
  // The estimate at 'now_ns', or none when there never was a tracked pose or the last one was
  // captured longer than the gap ago (odometry alone is not trusted longer).
  [[nodiscard]] std::optional<Pose2> Estimate(std::int64_t now_ns) const;
  [[nodiscard]] bool odometry_active() const { return odometry_steps_ > 0; }

 private:
  struct StepSample {
    std::int64_t ns;
    std::uint16_t left, right;
  };
  sim::Odometry odometry_;
  std::int64_t gap_ns_;
  std::int64_t last_tracked_ns_ = -1;
  std::uint64_t odometry_steps_ = 0;  // samples integrated since the last tracked pose
  std::deque<StepSample> history_;    // the samples of the last gap, oldest first
};

}  // namespace brids::bridge
