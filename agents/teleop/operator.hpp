// The human operator's console (thesis fig. 4.19: "human operator can control motion,
// actuation of each developed e-puck robot via keyboard"): the state machine from keys to
// what teleop publishes. A plain library: no DDS, no clock, no terminal.
//
// Keys (KeyHelp() prints them):
//   1..9, 0       select robot 1..9, 10 (Tab / Shift-Tab: next / previous). Selecting takes
//                 the robot over (it holds still); the previously selected robot is released
//                 back to its learner (or whatever else drives it).
//   arrows        drive the selected robot up / down / left / right in the arena (world frame,
//                 +y up, as on the overhead view) at the current speed until Space
//   Space         stop (hold the robot where it is)
//   + / -         speed up / down (levels 1..speed_levels of the wheel limit)
//   o p f g v     toggle odor pump 1, odor pump 2, fan 1, fan 2, vibration of the selected robot
//   s / a         start / abort a real-time episode (brids/operator)
//   e / c         engage / clear the e-stop (brids/estop; clearing also sends CLEAR_ESTOP)
//   r             release the selected robot
//   h, ?          show the keys
//   q, Ctrl-C, Ctrl-D   quit (the robot holds; the terminal is restored)
// While the e-stop is engaged motion keys are refused and the robot holds.
// Every key that does nothing says why in the reaction's message (never ignored silently).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agents/teleop/keys.hpp"
#include "idl/core/geometry.hpp"
#include "idl/dds/messages.hpp"

namespace brids::teleop {

// The actuator flags travel as they are on the wire (a plain value type, no DDS).
using Actuators = wire::Actuators;

enum class Heading { kNone, kUp, kDown, kLeft, kRight };

enum class Request {
  kEStopEngage,
  kEStopClear,  // EStop released + OperatorCommand CLEAR_ESTOP
  kStartEpisode,
  kAbortEpisode,
  kQuit,
};

struct Reaction {
  std::vector<Request> requests;
  std::optional<int> released;  // a robot handed back (hold it once, then stop writing for it)
  std::string message;          // one line for the status display ("" = nothing to say)
};

struct OperatorSettings {
  int robots = 3;         // robots 1..robots exist
  int speed_levels = 10;  // speed = level / speed_levels * max_speed_mm_s
  int initial_speed = 5;
  double max_speed_mm_s = 128.8;
  int initial_robot = 0;  // 0 = none selected
};

// What to publish for the selected robot.
struct Command {
  int robot = 0;
  Vec2 target{0, 0};
  Actuators actuators;
};

class Operator {
 public:
  // Throws std::invalid_argument naming the setting (robots < 1, speed levels < 1, initial
  // speed outside 1..levels, non-finite or non-positive speed, initial robot not in 1..robots).
  explicit Operator(OperatorSettings settings);

  Reaction Handle(const Key& key);

  // The selected robot's command given its current position: while driving, a target
  // 'speed * horizon_s' ahead in the heading (the backend moves toward it at most at the wheel
  // limit; refreshed every horizon_s it drives at the chosen speed); while stopped, the point
  // where it stopped. nullopt when no robot is selected.
  std::optional<Command> CommandFor(const Vec2& position, double horizon_s);

  [[nodiscard]] int selected() const { return selected_; }
  [[nodiscard]] Heading heading() const { return heading_; }
  [[nodiscard]] int speed_level() const { return speed_; }
  [[nodiscard]] double speed_mm_s() const;
  [[nodiscard]] bool estop() const { return estop_; }
  [[nodiscard]] Actuators actuators(int robot) const;
  [[nodiscard]] const OperatorSettings& settings() const { return settings_; }

 private:
  Reaction Select(int robot);
  Reaction Drive(Heading h);

  OperatorSettings settings_;
  int selected_ = 0;
  Heading heading_ = Heading::kNone;
  std::optional<Vec2> hold_;
  int speed_;
  bool estop_ = false;
  std::map<int, Actuators> actuators_;
};

std::string HeadingName(Heading h);

// The key summary, one line per group (for --help and the 'h' key).
std::vector<std::string> KeyHelp();

// What the status display shows.
struct Scene {
  std::map<int, Pose2> robots;  // by robot id
  std::optional<Pose2> beetle;
  std::optional<Vec2> goal;
  std::uint32_t episode = 0;
  std::uint32_t frame = 0;
  bool episode_running = false;
  std::vector<int> estop_sources;  // e-stops engaged on the bus (any source)
  int operator_readers = 0;        // matched readers of brids/operator (coordinator, simulator)
  // brids/telemetry: each robot's stop detail ("" while the bridge drives it); empty map: no
  // bridge on the bus.
  std::map<int, std::string> bridge_stops;
  std::string message;
};

// The status display: a few lines of at most 'width' characters (header, actuators, robot
// poses 'per_line' to a line, beetle, the bridge's stopped robots, message). The number of lines
// depends only on the robot count, so a redraw overwrites the previous one exactly.
std::vector<std::string> StatusLines(const Operator& op, const Scene& scene,
                                     std::size_t width = 100);

}  // namespace brids::teleop
