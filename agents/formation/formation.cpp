#include "agents/formation/formation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "agents/formation/assignment.hpp"

namespace brids::formation {

void CheckFormationParams(const FormationParams& p) {
  if (p.letters.empty()) throw std::invalid_argument("formation: no letters");
  if (!(std::isfinite(p.tolerance_mm) && p.tolerance_mm > 0)) {
    throw std::invalid_argument("formation: tolerance_mm must be > 0");
  }
  if (!(std::isfinite(p.timeout_s) && p.timeout_s > 0)) {
    throw std::invalid_argument("formation: timeout_s must be > 0");
  }
  if (!IsFinite(p.box.center) || !(std::isfinite(p.box.height_mm) && p.box.height_mm > 0)) {
    throw std::invalid_argument("formation: the letter box needs a finite centre and height > 0");
  }
  CheckSeparationParams(p.separation);
}

FormationController::FormationController(FormationParams params, std::size_t robots)
    : params_(std::move(params)), robots_(robots) {
  CheckFormationParams(params_);
  if (robots_ == 0) throw std::invalid_argument("formation: no robots");
}

void FormationController::Begin(std::span<const Vec2> robots, double now_s,
                                std::vector<Event>& events) {
  points_ = LetterPoints(letter(), robots_, params_.box);
  const std::vector<Vec2> from(robots.begin(), robots.end());
  const std::vector<std::size_t> a = AssignRobots(from, points_);
  goals_.resize(robots_);
  double worst = 0;
  for (std::size_t i = 0; i < robots_; ++i) {
    goals_[i] = points_[a[i]];
    worst = std::max(worst, (robots[i] - goals_[i]).norm());
  }
  started_at_s_ = now_s;
  formed_ = false;
  held_ = 0;
  events.push_back({EventKind::kLetterStarted, letter(), cycle_, worst, 0});
}

Output FormationController::Update(std::span<const Vec2> robots, std::span<const Vec2> obstacles,
                                   double now_s) {
  if (robots.size() != robots_) {
    throw std::invalid_argument("formation: " + std::to_string(robots.size()) +
                                " robot positions, expected " + std::to_string(robots_));
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (!IsFinite(robots[i])) {
      throw std::invalid_argument("formation: robot " + std::to_string(i + 1) +
                                  " has a non-finite position");
    }
  }
  Output out;
  if (finished_) {
    out.targets.assign(robots.begin(), robots.end());
    out.finished = true;
    return out;
  }
  if (!started_) {
    started_ = true;
    Begin(robots, now_s, out.events);
  }
  double worst = 0;
  for (std::size_t i = 0; i < robots_; ++i) worst = std::max(worst, (robots[i] - goals_[i]).norm());
  const double elapsed = now_s - started_at_s_;
  bool next = false;
  if (!formed_ && worst <= params_.tolerance_mm) {
    formed_ = true;
    out.events.push_back({EventKind::kLetterFormed, letter(), cycle_, worst, elapsed});
  } else if (formed_ && ++held_ >= params_.hold_periods) {
    next = true;
  } else if (!formed_ && elapsed > params_.timeout_s) {
    out.events.push_back({EventKind::kLetterTimedOut, letter(), cycle_, worst, elapsed});
    next = true;
  }
  if (next) {
    if (++index_ == params_.letters.size()) {
      index_ = 0;
      if (params_.cycles != 0 && cycle_ == params_.cycles) {
        finished_ = true;
        out.events.push_back({EventKind::kFinished, letter(), cycle_, worst, elapsed});
        out.targets.assign(robots.begin(), robots.end());
        out.finished = true;
        return out;
      }
      ++cycle_;
    }
    Begin(robots, now_s, out.events);
  }
  out.targets = SeparatedTargets(robots, goals_, obstacles, params_.separation);
  return out;
}

}  // namespace brids::formation
