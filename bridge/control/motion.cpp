#include "bridge/control/motion.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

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

namespace {
// 'w' turning in place as fast, without its forward/backward component.
sim::WheelSpeeds TurnOnly(const sim::WheelSpeeds& w) {
  const double turn = 0.5 * (w.right_steps_s - w.left_steps_s);
  return {-turn, turn};
}
// Travel direction of 'w' at heading 'theta' (zero when it turns in place).
Vec2 Travel(const sim::WheelSpeeds& w, double theta) {
  const double forward = 0.5 * (w.left_steps_s + w.right_steps_s);
  if (forward == 0) return Vec2::Zero();
  return UnitVector(theta) * (forward > 0 ? 1.0 : -1.0);
}
}  // namespace

WheelCommand ComputeWheels(const Pose2& robot, const Vec2& target,
                           const std::optional<Vec2>& beetle, const MotionParams& params,
                           const Geofence* fence) {
  if (!IsFinite(robot.position) || !std::isfinite(robot.theta) || !IsFinite(target)) return {};
  const Vec2 goal = ClearTarget(target, robot.position, beetle, params.clearance_mm);
  sim::WheelSpeeds w = sim::GoToPoint(robot, goal, params.drive, params.tolerance_mm);
  if (beetle && params.clearance_mm > 0) {
    const Vec2 away = robot.position - *beetle;
    if (away.norm() < params.clearance_mm && Travel(w, robot.theta).dot(away) < 0) w = TurnOnly(w);
  }
  if (fence && !fence->Contains(robot.position)) {
    // Outside: travel only back in, never further out along either axis.
    const Vec2 in = fence->Inward(robot.position), v = Travel(w, robot.theta);
    if (in.x() * v.x() < 0 || in.y() * v.y() < 0 || in.dot(v) <= 0) w = TurnOnly(w);
  }
  const double lim = params.drive.max_steps_per_s;
  auto to16 = [lim](double v) {
    return static_cast<std::int16_t>(std::lround(std::clamp(v, -lim, lim)));
  };
  return {to16(w.left_steps_s), to16(w.right_steps_s)};
}

PoseTracker::PoseTracker(const sim::DiffDriveParams& params, std::int64_t gap_ns)
    : odometry_(params, Pose2{}), gap_ns_(gap_ns) {}

void PoseTracker::Tracked(const Pose2& p, std::int64_t captured_ns) {
  odometry_.Reset(p);
  last_tracked_ns_ = captured_ns;
  odometry_steps_ = 0;
  // The counters at the capture: interpolated between the samples around it (the last one
  // before it when none is later); none before it: the next sample is the reference.
  auto after = std::upper_bound(history_.begin(), history_.end(), captured_ns,
                                [](std::int64_t t, const StepSample& s) { return t < s.ns; });
  if (after == history_.begin()) return;
  const StepSample& before = *std::prev(after);
  std::uint16_t left = before.left, right = before.right;
  if (after != history_.end()) {
    const double f =
        static_cast<double>(captured_ns - before.ns) / static_cast<double>(after->ns - before.ns);
    const auto at = [f](std::uint16_t a, std::uint16_t b) {
      const auto moved = static_cast<std::int16_t>(static_cast<std::uint16_t>(b - a));
      return static_cast<std::uint16_t>(a + std::lround(f * moved));
    };
    left = at(before.left, after->left);
    right = at(before.right, after->right);
  }
  odometry_.Update(left, right);
  for (; after != history_.end(); ++after) {
    odometry_.Update(after->left, after->right);
    ++odometry_steps_;
  }
}

void PoseTracker::Steps(std::uint16_t left, std::uint16_t right, std::int64_t sampled_ns) {
  history_.push_back({sampled_ns, left, right});
  while (history_.size() > 1 && history_.front().ns < sampled_ns - gap_ns_) history_.pop_front();
  if (last_tracked_ns_ < 0) return;
  odometry_.Update(left, right);
  ++odometry_steps_;
}

std::optional<Pose2> PoseTracker::Estimate(std::int64_t now_ns) const {
  if (last_tracked_ns_ < 0 || now_ns - last_tracked_ns_ > gap_ns_) return std::nullopt;
  return odometry_.pose();
}

}  // namespace brids::bridge
