#include "agents/formation/separation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace brids::formation {

namespace {

struct Limit {
  Vec2 n;          // unit vector toward the other body
  double allowed;  // the most the step may advance along n (>= 0)
};

// Cuts the components that break a limit (a few passes: one cut can break another limit),
// then scales the step down until every limit holds.
Vec2 Limited(Vec2 a, const std::vector<Limit>& limits) {
  for (int pass = 0; pass < 3; ++pass) {
    for (const Limit& l : limits) {
      const double along = a.dot(l.n);
      if (along > l.allowed) a -= (along - l.allowed) * l.n;
    }
  }
  double scale = 1;
  for (const Limit& l : limits) {
    const double along = a.dot(l.n);
    if (along > l.allowed) scale = std::min(scale, l.allowed / along);
  }
  return a * std::max(0.0, scale);
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("separation: " + what);
}

}  // namespace

void CheckSeparationParams(const SeparationParams& p) {
  const auto finite = [](double v) { return std::isfinite(v); };
  Require(finite(p.clearance_mm) && p.clearance_mm > 0, "clearance_mm must be > 0");
  Require(finite(p.lookahead_mm) && p.lookahead_mm > 0, "lookahead_mm must be > 0");
  Require(finite(p.margin_mm) && p.margin_mm >= 0, "margin_mm must be >= 0");
  Require(finite(p.sidestep_mm) && p.sidestep_mm >= 0, "sidestep_mm must be >= 0");
  Require(finite(p.obstacle_clearance_mm) && p.obstacle_clearance_mm >= 0,
          "obstacle_clearance_mm must be >= 0");
  Require(finite(p.arrived_mm) && p.arrived_mm >= 0, "arrived_mm must be >= 0");
}

std::vector<Vec2> SeparatedTargets(std::span<const Vec2> robots, std::span<const Vec2> goals,
                                   std::span<const Vec2> obstacles, const SeparationParams& p) {
  if (robots.size() != goals.size()) {
    throw std::invalid_argument("separation: " + std::to_string(robots.size()) + " robots but " +
                                std::to_string(goals.size()) + " goals");
  }
  std::vector<Vec2> targets(robots.size());
  std::vector<Limit> limits;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Vec2 p_i = robots[i];
    const Vec2 to_goal = goals[i] - p_i;
    const double want = std::min(to_goal.norm(), p.lookahead_mm);
    if (to_goal.norm() <= p.arrived_mm) {
      targets[i] = p_i;
      continue;
    }
    const Vec2 desired = to_goal * (want / to_goal.norm());
    limits.clear();
    const auto add = [&](const Vec2& other, double keep, double share) {
      const Vec2 d = other - p_i;
      const double dist = d.norm();
      // Two bodies at one point: any fixed direction (the step then never goes +x).
      const Vec2 n = dist > 0 ? Vec2(d / dist) : Vec2(1, 0);
      limits.push_back({n, std::max(0.0, (dist - keep) * share)});
    };
    for (std::size_t j = 0; j < robots.size(); ++j) {
      if (j != i) add(robots[j], p.clearance_mm + p.margin_mm, 0.5);
    }
    for (const Vec2& o : obstacles) add(o, p.obstacle_clearance_mm + p.margin_mm, 1.0);
    Vec2 step = Limited(desired, limits);
    if (step.norm() < 0.25 * want && !limits.empty()) {
      // Blocked: step aside to the right of the limit that cut the most.
      const Limit* worst = &limits.front();
      for (const Limit& l : limits) {
        if (desired.dot(l.n) - l.allowed > desired.dot(worst->n) - worst->allowed) worst = &l;
      }
      const Vec2 right(worst->n.y(), -worst->n.x());
      step = Limited(step + p.sidestep_mm * right, limits);
    }
    targets[i] = p_i + step;
  }
  return targets;
}

}  // namespace brids::formation
