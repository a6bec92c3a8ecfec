#include "simulator/kinematics/diff_drive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace brids::sim {
namespace {

void RequirePositive(double v, const char* field) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw std::invalid_argument(std::string("world.robot.") + field + ": " + std::to_string(v) +
                                " must be finite and > 0");
  }
}

double ClampSpeed(double s, double limit) {
  if (!std::isfinite(s)) return 0.0;
  return std::clamp(s, -limit, limit);
}

// sin(x)/x, accurate near 0.
double Sinc(double x) {
  if (std::abs(x) < 1e-4) return 1.0 - x * x / 6.0;
  return std::sin(x) / x;
}

}  // namespace

DiffDriveParams DiffDriveParams::FromConfig(const config::RobotBody& body) {
  DiffDriveParams p;
  p.wheel_radius_mm = body.wheel_radius_mm();
  p.axle_mm = body.axle_mm();
  p.steps_per_rev = body.steps_per_rev();
  p.max_steps_per_s = body.max_steps_per_s();
  RequirePositive(p.wheel_radius_mm, "wheel_radius_mm");
  RequirePositive(p.axle_mm, "axle_mm");
  RequirePositive(p.steps_per_rev, "steps_per_rev");
  RequirePositive(p.max_steps_per_s, "max_steps_per_s");
  return p;
}

double DiffDriveParams::mm_per_step() const { return kTwoPi * wheel_radius_mm / steps_per_rev; }

double DiffDriveParams::max_speed_mm_s() const { return max_steps_per_s * mm_per_step(); }

Pose2 IntegrateWheelTravel(const Pose2& p, double left_mm, double right_mm, double axle_mm) {
  const double ds = 0.5 * (left_mm + right_mm);
  const double dtheta = (right_mm - left_mm) / axle_mm;
  // The chord of the arc has length ds * sinc(dtheta/2) and points along the mean heading.
  const double chord = ds * Sinc(0.5 * dtheta);
  const double mid = p.theta + 0.5 * dtheta;
  Pose2 out;
  out.position = p.position + chord * UnitVector(mid);
  out.theta = WrapTwoPi(p.theta + dtheta);
  return out;
}

Pose2 IntegrateWheels(const Pose2& p, WheelSpeeds w, double dt_s, const DiffDriveParams& params) {
  const double k = params.mm_per_step() * dt_s;
  const double left = ClampSpeed(w.left_steps_s, params.max_steps_per_s) * k;
  const double right = ClampSpeed(w.right_steps_s, params.max_steps_per_s) * k;
  return IntegrateWheelTravel(p, left, right, params.axle_mm);
}

WheelSpeeds GoToPoint(const Pose2& p, const Vec2& target, const DiffDriveParams& params,
                      double tolerance_mm) {
  if (!IsFinite(target) || !IsFinite(p.position) || !std::isfinite(p.theta)) return {};
  const Vec2 d = target - p.position;
  const double dist = d.norm();
  if (dist <= tolerance_mm) return {};
  const double error = WrapPi(std::atan2(d.y(), d.x()) - p.theta);
  const double vmax = params.max_speed_mm_s();
  // Forward speed falls with cos(error) and is zero beyond 90 degrees (turn in place).
  const double v =
      std::min(vmax, params.distance_gain_per_s * dist) * std::max(0.0, std::cos(error));
  const double omega = params.heading_gain_per_s * error;
  const double half = 0.5 * params.axle_mm * omega;
  const double per_step = params.mm_per_step();
  double left = (v - half) / per_step;
  double right = (v + half) / per_step;
  const double peak = std::max(std::abs(left), std::abs(right));
  if (peak > params.max_steps_per_s) {
    const double scale = params.max_steps_per_s / peak;
    left *= scale;
    right *= scale;
  }
  return {left, right};
}

}  // namespace brids::sim
