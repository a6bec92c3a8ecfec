#include "agents/learning/state_space.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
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
      surface_offset_mm_(cfg.distance_to_surface() ? robot_radius_mm + insect_radius_mm : 0.0),
      teammate_bearings_(cfg.teammate_bearings()),
      teammate_radius_mm_(cfg.teammate_radius_mm()) {
  if (edges_.empty()) edges_ = {10.0, 30.0, 60.0, 100.0};  // thesis sec. 3.3
  if (!std::is_sorted(edges_.begin(), edges_.end()) || theta_bins_ == 0 || phi_bins_ == 0) {
    throw std::invalid_argument("state space: distance edges must ascend and bin counts be > 0");
  }
  if (frame_ == config::StateSpace::INSECT_GOAL) {
    std::vector<double> deg(cfg.behind_edges_deg().begin(), cfg.behind_edges_deg().end());
    if (deg.empty()) deg = {10.0, 25.0, 45.0, 90.0, 135.0};
    for (std::size_t i = 0; i < deg.size(); ++i) {
      if (!(deg[i] > 0.0 && deg[i] < 180.0) || (i > 0 && !(deg[i] > deg[i - 1]))) {
        throw std::invalid_argument(
            "learning.state.behind_edges_deg: edges must ascend strictly within (0, 180) deg");
      }
      behind_edges_.push_back(deg[i] * std::numbers::pi / 180.0);
    }
    theta_bins_ = 1;
    phi_bins_ = 2 * static_cast<std::uint32_t>(behind_edges_.size()) + 1;
  }
}

double StateSpace::ReferenceAngle(const Observation& o) const {
  return frame_ == config::StateSpace::WORLD ? 0.0 : Bearing(o.insect, o.goal);
}

std::uint32_t StateSpace::BehindBin(double angle_from_behind) const {
  // angle_from_behind in [-pi, pi): centre bin n for |a| below the first edge, n + k (left,
  // a > 0) or n - k (right) for |a| in [edge k-1, edge k).
  const auto n = static_cast<std::uint32_t>(behind_edges_.size());
  const auto k = static_cast<std::uint32_t>(
      std::upper_bound(behind_edges_.begin(), behind_edges_.end(), std::abs(angle_from_behind)) -
      behind_edges_.begin());
  return angle_from_behind >= 0.0 ? n + k : n - k;
}

std::uint32_t StateSpace::DistanceBin(double distance_mm) const {
  // Bin i holds [edge[i-1], edge[i]); the last bin is open-ended.
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), distance_mm);
  return static_cast<std::uint32_t>(it - edges_.begin());
}

std::uint32_t StateSpace::TeammateBin(const Observation& o, double reference) const {
  if (teammate_bearings_ == 0) return 0;
  const Vec2* nearest = nullptr;
  double best = teammate_radius_mm_;
  for (const Vec2& t : o.teammates) {
    const double d = (t - o.insect).norm();
    if (d <= best) {
      best = d;
      nearest = &t;
    }
  }
  if (nearest == nullptr) return 0;
  return 1 + AngleBin(Bearing(o.insect, *nearest) - reference, teammate_bearings_);
}

StateSpace::Encoded StateSpace::EncodeFull(const Observation& o) const {
  const double goal_bearing = Bearing(o.insect, o.goal);
  const double ref = frame_ == config::StateSpace::WORLD ? 0.0 : goal_bearing;
  const double distance = std::max(0.0, (o.robot - o.insect).norm() - surface_offset_mm_);
  const std::uint32_t d = DistanceBin(distance);
  std::uint32_t base = 0;
  if (frame_ == config::StateSpace::INSECT_GOAL) {
    const double from_behind = WrapPi(Bearing(o.insect, o.robot) - ref - std::numbers::pi);
    base = d * phi_bins_ + BehindBin(from_behind);
  } else {
    const std::uint32_t theta = AngleBin(goal_bearing - ref, theta_bins_);
    const std::uint32_t phi = AngleBin(Bearing(o.insect, o.robot) - ref, phi_bins_);
    base = (d * theta_bins_ + theta) * phi_bins_ + phi;
  }
  if (teammate_bearings_ == 0) return {base, ref, goal_bearing};
  return {base * teammate_bins() + TeammateBin(o, ref), ref, goal_bearing};
}

StateSpace::Parts StateSpace::Decode(std::uint32_t state) const {
  if (state >= size()) throw std::out_of_range("state " + std::to_string(state) + " out of range");
  const std::uint32_t t = state % teammate_bins();
  const std::uint32_t s = state / teammate_bins();
  return {s / (theta_bins_ * phi_bins_), (s / phi_bins_) % theta_bins_, s % phi_bins_, t};
}

double StateSpace::PhiCentre(std::uint32_t phi) const {
  if (phi >= phi_bins_) throw std::out_of_range("phi bin " + std::to_string(phi) + " out of range");
  if (frame_ != config::StateSpace::INSECT_GOAL) return kTwoPi * phi / phi_bins_;
  const auto n = static_cast<std::int64_t>(behind_edges_.size());
  const std::int64_t k = static_cast<std::int64_t>(phi) - n;  // signed edges from behind
  if (k == 0) return std::numbers::pi;
  const auto m = static_cast<std::size_t>(std::abs(k));
  const double lo = behind_edges_[m - 1];
  const double hi = m < behind_edges_.size() ? behind_edges_[m] : std::numbers::pi;
  return std::numbers::pi + (k > 0 ? 0.5 : -0.5) * (lo + hi);
}

ActionSet::ActionSet(const config::ActionSet& cfg)
    : step_mm_(cfg.step_mm()), include_stay_(cfg.include_stay()) {}

void ActionSet::CheckReachable(double max_move_mm) const {
  if (step_mm_ <= max_move_mm) return;
  std::ostringstream m;
  m << "learning.actions.step_mm: " << step_mm_
    << " mm is longer than the longest move a robot makes in one iteration, " << max_move_mm
    << " mm (world.robot's max wheel speed x world.iteration_period_s); the move would be "
       "clipped to that, so the step taken would not be the step configured. Use a step_mm <= "
    << max_move_mm << ", or a higher wheel speed or a longer iteration";
  throw std::invalid_argument(m.str());
}

Vec2 ActionSet::Target(const Vec2& robot, std::uint32_t action, double reference) const {
  if (action >= size()) {
    throw std::out_of_range("action index " + std::to_string(action) + " is not in [0, " +
                            std::to_string(size()) + ")");
  }
  if (IsStay(action)) return robot;
  return robot + step_mm_ * UnitVector(reference + action * (kTwoPi / 8.0));
}

}  // namespace brids::agents
