// The formation controller (thesis fig. 4.7/4.8): N robots form the letters G, I, S, T in
// turn. A plain library: time comes in as an argument, no DDS, no randomness.
//
// For each letter: its N points (letters.hpp) are assigned to the robots by the optimal
// assignment (least total distance, assignment.hpp); every period each robot gets a target
// from the separation rule (separation.hpp) toward its point. The letter is formed when every
// robot is within 'tolerance_mm' of its point; the robots then hold it for 'hold_periods'
// updates and the next letter begins. A letter not formed within 'timeout_s' is given up
// (an event says so) and the next one begins. After the last letter the cycle starts again,
// 'cycles' times (0 = for ever); then the controller is finished and holds every robot.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "agents/formation/letters.hpp"
#include "agents/formation/separation.hpp"

namespace brids::formation {

struct FormationParams {
  std::vector<Letter> letters{Letter::kG, Letter::kI, Letter::kS, Letter::kT};
  LetterBox box;
  double tolerance_mm = 10;
  std::uint32_t hold_periods = 10;
  double timeout_s = 90;
  std::uint32_t cycles = 0;  // 0 = for ever
  SeparationParams separation;
};

// Throws std::invalid_argument naming the field (no letters, tolerance or timeout not > 0,
// bad separation parameters, non-finite box).
void CheckFormationParams(const FormationParams& p);

enum class EventKind { kLetterStarted, kLetterFormed, kLetterTimedOut, kFinished };

struct Event {
  EventKind kind;
  Letter letter;
  std::uint32_t cycle;  // 1-based
  double max_error_mm;  // largest robot-to-point distance at the event
  double elapsed_s;     // since the letter started
};

struct Output {
  std::vector<Vec2> targets;  // one per robot
  std::vector<Event> events;
  bool finished = false;
};

class FormationController {
 public:
  FormationController(FormationParams params, std::size_t robots);

  // One period: 'robots' are the robots' positions (index i = robot i+1), 'obstacles' other
  // bodies to keep clear of (the beetle), 'now_s' any monotonic time in seconds. Throws
  // std::invalid_argument for a wrong robot count or a non-finite position (naming the robot).
  Output Update(std::span<const Vec2> robots, std::span<const Vec2> obstacles, double now_s);

  [[nodiscard]] Letter letter() const { return params_.letters[index_]; }
  // The current letter's points and each robot's point (goals()[i] for robot i+1).
  [[nodiscard]] const std::vector<Vec2>& points() const { return points_; }
  [[nodiscard]] const std::vector<Vec2>& goals() const { return goals_; }
  [[nodiscard]] const FormationParams& params() const { return params_; }

 private:
  void Begin(std::span<const Vec2> robots, double now_s, std::vector<Event>& events);

  FormationParams params_;
  std::size_t robots_;
  bool started_ = false;
  bool finished_ = false;
  bool formed_ = false;
  std::size_t index_ = 0;
  std::uint32_t cycle_ = 1;
  std::uint32_t held_ = 0;
  double started_at_s_ = 0;
  std::vector<Vec2> points_;
  std::vector<Vec2> goals_;
};

}  // namespace brids::formation
