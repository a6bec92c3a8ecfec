#include "agents/teleop/operator.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

namespace brids::teleop {

namespace {

std::string Robot(int id) { return "robot " + std::to_string(id); }

std::string OnOff(bool b) { return b ? "ON" : "off"; }

Vec2 Direction(Heading h) {
  switch (h) {
    case Heading::kUp:
      return {0, 1};
    case Heading::kDown:
      return {0, -1};
    case Heading::kLeft:
      return {-1, 0};
    case Heading::kRight:
      return {1, 0};
    case Heading::kNone:
      break;
  }
  return {0, 0};
}

std::string PoseText(const Pose2& p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%4.0f,%4.0f) %3.0fdeg", p.position.x(), p.position.y(),
                p.theta * 180 / std::numbers::pi);
  return buf;
}

std::string Mm(double v) { return std::to_string(static_cast<long>(std::lround(v))); }

}  // namespace

std::string HeadingName(Heading h) {
  switch (h) {
    case Heading::kUp:
      return "up";
    case Heading::kDown:
      return "down";
    case Heading::kLeft:
      return "left";
    case Heading::kRight:
      return "right";
    case Heading::kNone:
      break;
  }
  return "stopped";
}

std::vector<std::string> KeyHelp() {
  return {
      "1..9, 0   select robot 1..9, 10 (Tab / Shift-Tab: next / previous); the previous one is "
      "released",
      "arrows    drive the selected robot up / down / left / right (arena frame, +y up)",
      "Space     stop (hold where it is)        + / -   speed up / down",
      "o p f g v toggle odor pump 1, odor pump 2, fan 1, fan 2, vibration",
      "s / a     start / abort an episode       e / c   engage / clear the e-stop",
      "r         release the selected robot     h, ?    keys",
      "q, Ctrl-C, Ctrl-D   quit",
  };
}

Operator::Operator(OperatorSettings settings)
    : settings_(settings), speed_(settings.initial_speed) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("teleop: " + what); };
  if (settings_.robots < 1) bad("robots must be >= 1");
  if (settings_.speed_levels < 1) bad("speed levels must be >= 1");
  if (settings_.initial_speed < 1 || settings_.initial_speed > settings_.speed_levels) {
    bad("initial speed " + std::to_string(settings_.initial_speed) + " is not in 1.." +
        std::to_string(settings_.speed_levels));
  }
  if (!(std::isfinite(settings_.max_speed_mm_s) && settings_.max_speed_mm_s > 0)) {
    bad("max speed must be finite and > 0");
  }
  if (settings_.initial_robot < 0 || settings_.initial_robot > settings_.robots) {
    bad(Robot(settings_.initial_robot) + " is not in this deployment (robots 1.." +
        std::to_string(settings_.robots) + ")");
  }
  selected_ = settings_.initial_robot;
}

double Operator::speed_mm_s() const {
  return settings_.max_speed_mm_s * speed_ / settings_.speed_levels;
}

Actuators Operator::actuators(int robot) const {
  const auto it = actuators_.find(robot);
  return it == actuators_.end() ? Actuators{} : it->second;
}

Reaction Operator::Select(int robot) {
  Reaction r;
  if (robot < 1 || robot > settings_.robots) {
    r.message = Robot(robot) + " is not in this deployment (robots 1.." +
                std::to_string(settings_.robots) + ")";
    return r;
  }
  if (robot == selected_) {
    r.message = Robot(robot) + " is already selected";
    return r;
  }
  r.message = Robot(robot) + " selected (holds)";
  if (selected_ != 0) {
    r.released = selected_;
    r.message += "; " + Robot(selected_) + " released";
  }
  selected_ = robot;
  heading_ = Heading::kNone;
  hold_.reset();
  return r;
}

Reaction Operator::Drive(Heading h) {
  Reaction r;
  if (selected_ == 0) {
    r.message = "no robot selected: press 1..9, 0 or Tab first";
  } else if (estop_) {
    r.message = "e-stop engaged: motion refused (press c to clear it)";
  } else {
    heading_ = h;
    hold_.reset();
    r.message =
        Robot(selected_) + " drives " + HeadingName(h) + " at " + Mm(speed_mm_s()) + " mm/s";
  }
  return r;
}

Reaction Operator::Handle(const Key& key) {
  Reaction r;
  switch (key.kind) {
    case KeyKind::kUp:
      return Drive(Heading::kUp);
    case KeyKind::kDown:
      return Drive(Heading::kDown);
    case KeyKind::kLeft:
      return Drive(Heading::kLeft);
    case KeyKind::kRight:
      return Drive(Heading::kRight);
    case KeyKind::kTab:
      return Select(selected_ % settings_.robots + 1);
    case KeyKind::kBackTab:
      return Select(selected_ <= 1 ? settings_.robots : selected_ - 1);
    case KeyKind::kEscape:
      r.message = "unknown key Esc (the e-stop is e): press h for the keys";
      return r;
    case KeyKind::kUnknown:
      r.message = "unknown key " + Describe(key) + ": press h for the keys";
      return r;
    case KeyKind::kChar:
      break;
  }
  const char c = key.ch;
  if (c >= '1' && c <= '9') return Select(c - '0');
  if (c == '0') return Select(10);
  Actuators* act = selected_ != 0 ? &actuators_[selected_] : nullptr;
  const auto toggle = [&](bool Actuators::*field, const char* name) {
    if (act == nullptr) {
      r.message = "no robot selected: press 1..9, 0 or Tab first";
      return;
    }
    act->*field = !(act->*field);
    r.message = Robot(selected_) + ": " + name + " " + OnOff(act->*field);
  };
  switch (c) {
    case ' ':
      if (selected_ == 0) {
        r.message = "no robot selected: press 1..9, 0 or Tab first";
      } else {
        heading_ = Heading::kNone;
        r.message = Robot(selected_) + " stops";
      }
      break;
    case '+':
    case '=':
      if (speed_ == settings_.speed_levels) {
        r.message = "speed is at the top already";
      } else {
        ++speed_;
      }
      break;
    case '-':
    case '_':
      if (speed_ == 1) {
        r.message = "speed is at the bottom already";
      } else {
        --speed_;
      }
      break;
    case 'o':
      toggle(&Actuators::odor_pump_1, "odor pump 1");
      break;
    case 'p':
      toggle(&Actuators::odor_pump_2, "odor pump 2");
      break;
    case 'f':
      toggle(&Actuators::fan_1, "fan 1");
      break;
    case 'g':
      toggle(&Actuators::fan_2, "fan 2");
      break;
    case 'v':
      toggle(&Actuators::vibration, "vibration");
      break;
    case 's':
      if (estop_) {
        r.message = "e-stop engaged: clear it (c) before starting an episode";
      } else {
        r.requests.push_back(Request::kStartEpisode);
        r.message = "start of an episode requested";
      }
      break;
    case 'a':
      r.requests.push_back(Request::kAbortEpisode);
      r.message = "abort of the episode requested";
      break;
    case 'e':
      estop_ = true;
      heading_ = Heading::kNone;
      r.requests.push_back(Request::kEStopEngage);
      r.message = "E-STOP engaged: every robot stops (c clears)";
      break;
    case 'c':
      r.message = estop_ ? "e-stop cleared" : "CLEAR_ESTOP sent (this console had not engaged it)";
      estop_ = false;
      r.requests.push_back(Request::kEStopClear);
      break;
    case 'r':
      if (selected_ == 0) {
        r.message = "no robot selected: nothing to release";
      } else {
        r.released = selected_;
        r.message = Robot(selected_) + " released";
        selected_ = 0;
        heading_ = Heading::kNone;
        hold_.reset();
      }
      break;
    case 'h':
    case '?':
      r.message =
          "keys: 1-9,0 select  arrows drive  Space stop  +/- speed  o p f g v actuators  s/a "
          "episode  e/c e-stop  r release  q quit";
      break;
    case 'q':
    case '\x03':
    case '\x04':
      heading_ = Heading::kNone;
      r.requests.push_back(Request::kQuit);
      r.message = "quit";
      break;
    default:
      r.message = "unknown key " + Describe(key) + ": press h for the keys";
      break;
  }
  if ((c == '+' || c == '=' || c == '-' || c == '_') && r.message.empty()) {
    r.message = "speed " + std::to_string(speed_) + "/" + std::to_string(settings_.speed_levels) +
                " (" + Mm(speed_mm_s()) + " mm/s)";
  }
  return r;
}

std::optional<Command> Operator::CommandFor(const Vec2& position, double horizon_s) {
  if (selected_ == 0) return std::nullopt;
  Command cmd{selected_, position, actuators(selected_)};
  if (heading_ == Heading::kNone || estop_) {
    if (!hold_) hold_ = position;
    cmd.target = *hold_;
  } else {
    hold_.reset();
    cmd.target = position + Direction(heading_) * (speed_mm_s() * horizon_s);
  }
  return cmd;
}

std::vector<std::string> StatusLines(const Operator& op, const Scene& scene, std::size_t width) {
  constexpr int kPerLine = 4;
  std::vector<std::string> lines;
  std::string head = "BRIDS teleop | ";
  if (op.selected() == 0) {
    head += "no robot selected";
  } else {
    head += Robot(op.selected()) + " " + HeadingName(op.heading());
  }
  head += " | speed " + std::to_string(op.speed_level()) + "/" +
          std::to_string(op.settings().speed_levels) + " (" + Mm(op.speed_mm_s()) +
          " mm/s) | episode " + std::to_string(scene.episode) + " frame " +
          std::to_string(scene.frame) + (scene.episode_running ? " running" : "") +
          " | operator readers " + std::to_string(scene.operator_readers) + " | E-STOP ";
  if (scene.estop_sources.empty() && !op.estop()) {
    head += "clear";
  } else {
    head += "ENGAGED";
    for (int s : scene.estop_sources) head += " #" + std::to_string(s);
  }
  lines.push_back(head);

  if (op.selected() == 0) {
    lines.push_back("actuators: (select a robot)");
  } else {
    const Actuators a = op.actuators(op.selected());
    lines.push_back("actuators of " + Robot(op.selected()) + ": odor pump 1 " +
                    OnOff(a.odor_pump_1) + "  odor pump 2 " + OnOff(a.odor_pump_2) + "  fan 1 " +
                    OnOff(a.fan_1) + "  fan 2 " + OnOff(a.fan_2) + "  vibration " +
                    OnOff(a.vibration));
  }
  const int robots = op.settings().robots;
  for (int first = 1; first <= robots; first += kPerLine) {
    std::string line = first == 1 ? "robots:" : "       ";
    for (int id = first; id < first + kPerLine && id <= robots; ++id) {
      const auto it = scene.robots.find(id);
      line += (id == op.selected() ? "  *" : "   ") + std::to_string(id) + " ";
      line += it == scene.robots.end() ? std::string("(no pose yet)      ") : PoseText(it->second);
    }
    lines.push_back(line);
  }
  std::string beetle = "beetle: ";
  beetle += scene.beetle ? PoseText(*scene.beetle) : std::string("(no pose yet)");
  if (scene.goal) {
    beetle += " | goal (" + Mm(scene.goal->x()) + ", " + Mm(scene.goal->y()) + ")";
    if (scene.beetle) beetle += " at " + Mm((scene.beetle->position - *scene.goal).norm()) + " mm";
  }
  lines.push_back(beetle);
  std::string bridge = "bridge: ";
  for (const auto& [id, why] : scene.bridge_stops) {
    if (!why.empty()) bridge += (bridge.size() > 8 ? "; " : "") + Robot(id) + ": " + why;
  }
  if (bridge.size() == 8) bridge += scene.bridge_stops.empty() ? "(no telemetry)" : "all driven";
  lines.push_back(bridge);
  lines.push_back("> " + scene.message);
  for (auto& l : lines) {
    if (l.size() > width) l.resize(width);
  }
  return lines;
}

}  // namespace brids::teleop
