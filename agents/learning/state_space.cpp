#include "agents/learning/state_space.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace brids::agents {

std::uint32_t AngleBin(double angle, std::uint32_t bins) {
  const double width = kTwoPi / bins;
  const auto bin = static_cast<std::uint32_t>(WrapTwoPi(angle + 0.5 * width) / width);
  return bin >= bins ? 0 : bin;  // guard against rounding at exactly 2*pi
}

StateSpace::StateSpace(const config::StateSpace& cfg, double robot_radius_mm,
                       double insect_radius_mm)
    : edges_(cfg.distance_edges_mm().begin(), cfg.distance_edges_mm().end()),
      theta_bins_(cfg.goal_bearings()),
      phi_bins_(cfg.robot_bearings()),
      frame_(cfg.frame()),
      surface_offset_mm_(cfg.distance_to_surface() ? robot_radius_mm + insect_radius_mm : 0.0) {
  if (edges_.empty()) edges_ = {10.0, 30.0, 60.0, 100.0};  // thesis sec. 3.3
  if (!std::is_sorted(edges_.begin(), edges_.end()) || theta_bins_ == 0 || phi_bins_ == 0) {
    throw std::invalid_argument("state space: distance edges must ascend and bin counts be > 0");
  }
}

double StateSpace::ReferenceAngle(const Observation& o) const {
  return frame_ == config::StateSpace::GOAL_RELATIVE ? Bearing(o.insect, o.goal) : 0.0;
}

std::uint32_t StateSpace::DistanceBin(double distance_mm) const {
  // Bin i holds [edge[i-1], edge[i]); the last bin is open-ended.
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), distance_mm);
  return static_cast<std::uint32_t>(it - edges_.begin());
}

StateSpace::Encoded StateSpace::EncodeFull(const Observation& o) const {
  const double goal_bearing = Bearing(o.insect, o.goal);
  const double ref = frame_ == config::StateSpace::GOAL_RELATIVE ? goal_bearing : 0.0;
  const double distance = std::max(0.0, (o.robot - o.insect).norm() - surface_offset_mm_);
  const std::uint32_t d = DistanceBin(distance);
  const std::uint32_t theta = AngleBin(goal_bearing - ref, theta_bins_);
  const std::uint32_t phi = AngleBin(Bearing(o.insect, o.robot) - ref, phi_bins_);
  return {(d * theta_bins_ + theta) * phi_bins_ + phi, ref, goal_bearing};
}

StateSpace::Parts StateSpace::Decode(std::uint32_t state) const {
  if (state >= size()) throw std::out_of_range("state " + std::to_string(state) + " out of range");
  return {state / (theta_bins_ * phi_bins_), (state / phi_bins_) % theta_bins_, state % phi_bins_};
}

ActionSet::ActionSet(const config::ActionSet& cfg)
    : step_mm_(cfg.step_mm()), include_stay_(cfg.include_stay()) {}

Vec2 ActionSet::Target(const Vec2& robot, std::uint32_t action, double reference) const {
  if (action >= size()) {
    throw std::out_of_range("action index " + std::to_string(action) + " is not in [0, " +
                            std::to_string(size()) + ")");
  }
  if (IsStay(action)) return robot;
  return robot + step_mm_ * UnitVector(reference + action * (kTwoPi / 8.0));
}

}  // namespace brids::agents
