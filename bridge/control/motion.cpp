#include "bridge/control/motion.hpp"

#include <algorithm>
#include <cmath>

namespace brids::bridge {

MotionParams MotionParams::FromConfig(const config::RobotBody& body,
                                      const config::BridgeControl& c) {
  MotionParams m;
  m.drive = sim::DiffDriveParams::FromConfig(body);
  m.drive.max_steps_per_s = std::min(m.drive.max_steps_per_s, c.wheel_limit_steps_s());
  m.drive.distance_gain_per_s = c.distance_gain_per_s();
  m.drive.heading_gain_per_s = c.heading_gain_per_s();
  m.tolerance_mm = c.tolerance_mm();
  m.clearance_mm = c.beetle_clearance_mm();
  return m;
}

Vec2 ClearTarget(const Vec2& target, const Vec2& robot, const std::optional<Vec2>& beetle,
                 double clearance_mm) {
  if (!beetle || clearance_mm <= 0) return target;
  Vec2 d = target - *beetle;
  if (d.norm() >= clearance_mm) return target;
  if (d.norm() < 1e-9) d = robot - *beetle;
  if (d.norm() < 1e-9) d = Vec2(1, 0);
  return *beetle + d.normalized() * clearance_mm;
}

WheelCommand ComputeWheels(const Pose2& robot, const Vec2& target,
                           const std::optional<Vec2>& beetle, const MotionParams& params) {
  if (!IsFinite(robot.position) || !std::isfinite(robot.theta) || !IsFinite(target)) return {};
  const Vec2 goal = ClearTarget(target, robot.position, beetle, params.clearance_mm);
  sim::WheelSpeeds w = sim::GoToPoint(robot, goal, params.drive, params.tolerance_mm);
  if (beetle && params.clearance_mm > 0) {
    const Vec2 away = robot.position - *beetle;
    if (away.norm() < params.clearance_mm) {
      const double forward = 0.5 * (w.left_steps_s + w.right_steps_s);
      const double along = away.dot(UnitVector(robot.theta));  // >0: heading away
      if ((forward > 0 && along < 0) || (forward < 0 && along > 0)) {
        const double turn = 0.5 * (w.right_steps_s - w.left_steps_s);
        w = {-turn, turn};
      }
    }
  }
  const double lim = params.drive.max_steps_per_s;
  auto to16 = [lim](double v) {
    return static_cast<std::int16_t>(std::lround(std::clamp(v, -lim, lim)));
  };
  return {to16(w.left_steps_s), to16(w.right_steps_s)};
}

PoseTracker::PoseTracker(const sim::DiffDriveParams& params, std::int64_t gap_ns)
    : odometry_(params, Pose2{}), gap_ns_(gap_ns) {}

void PoseTracker::Tracked(const Pose2& p, std::int64_t now_ns) {
  odometry_.Reset(p);
  last_tracked_ns_ = now_ns;
  odometry_steps_ = 0;
}

void PoseTracker::Steps(std::uint16_t left, std::uint16_t right) {
  if (last_tracked_ns_ < 0) return;
  odometry_.Update(left, right);
  ++odometry_steps_;
}

std::optional<Pose2> PoseTracker::Estimate(std::int64_t now_ns) const {
  if (last_tracked_ns_ < 0 || now_ns - last_tracked_ns_ > gap_ns_) return std::nullopt;
  return odometry_.pose();
}

}  // namespace brids::bridge
