#include "agents/teleop/teleop_node.hpp"

#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "agents/teleop/terminal.hpp"
#include "simulator/kinematics/diff_drive.hpp"

namespace brids::teleop {

namespace {

using Clock = std::chrono::steady_clock;

void WriteAll(int fd, const std::string& text) {
  std::size_t at = 0;
  while (at < text.size()) {
    const ssize_t n = write(fd, text.data() + at, text.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the terminal went away: nothing left to show
    at += static_cast<std::size_t>(n);
  }
}

std::size_t TerminalWidth() {
  winsize w{};
  if (ioctl(STDOUT_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col >= 40) return w.ws_col - 1;
  return 100;
}

OperatorSettings Settings(const dds::NodeContext& ctx, const TeleopNode::Flags& f) {
  OperatorSettings s;
  s.robots = static_cast<int>(ctx.config().episode().agents());
  s.initial_speed = f.speed;
  s.max_speed_mm_s =
      sim::DiffDriveParams::FromConfig(ctx.config().world().robot()).max_speed_mm_s();
  s.initial_robot = f.robot;
  if (f.robot < 0 || f.robot > s.robots) {
    throw config::ConfigError("--robot " + std::to_string(f.robot) +
                              " is not in this deployment (robots 1.." + std::to_string(s.robots) +
                              ", 0 = none)");
  }
  if (f.speed < 1 || f.speed > s.speed_levels) {
    throw config::ConfigError("--speed " + std::to_string(f.speed) + " is not in 1.." +
                              std::to_string(s.speed_levels));
  }
  if (!(std::isfinite(f.period_s) && f.period_s >= 0.01 && f.period_s <= 5)) {
    throw config::ConfigError("--period-s " + std::to_string(f.period_s) + " is not in 0.01..5 s");
  }
  if (isatty(STDIN_FILENO) == 0) {
    throw config::ConfigError(
        "stdin is not a terminal: brids_teleop reads keys from an interactive terminal (run it "
        "in a terminal or under tmux; --help lists the keys)");
  }
  return s;
}

}  // namespace

void TeleopNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("--robot", f.robot, "robot selected at start (0 = none)");
  app.add_option("--source-id", f.source_id, "this console's id on brids/estop and brids/operator");
  app.add_option("--period-s", f.period_s,
                 "the selected robot's command is refreshed this often (s, 0.01..5)");
  app.add_option("--speed", f.speed, "initial speed level (1..10 tenths of the wheel limit)");
  std::string keys = "\nKeys:\n";
  for (const auto& line : KeyHelp()) keys += "  " + line + "\n";
  keys += "The selected robot is driven through brids/action with ownership strength " +
          std::to_string(dds::kOperatorStrength) +
          " (learners: 10, formation: 50), so it obeys the operator, not its learner.\n";
  app.footer(keys);
}

TeleopNode::TeleopNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      flags_(flags),
      op_(Settings(ctx, flags)),
      poses_(ctx.MakeReader(dds::kPoseTopic)),
      frames_(ctx.MakeReader(dds::kFrameTopic)),
      estops_in_(ctx.MakeReader(dds::kEStopTopic)),
      telemetry_(ctx.MakeReader(dds::kTelemetryTopic)),
      bus_(ctx, flags.source_id, "teleop"),
      ansi_(isatty(STDOUT_FILENO) != 0) {
  if (ctx.config().world().has_goal()) {
    scene_.goal = Vec2(ctx.config().world().goal().x_mm(), ctx.config().world().goal().y_mm());
  }
}

void TeleopNode::Say(const std::string& message) {
  if (message.empty()) return;
  scene_.message = message;
  if (!ansi_ || isatty(STDERR_FILENO) == 0) ctx_.log().info("{}", message);
}

void TeleopNode::Publish(const Command& c) {
  auto it = actions_.find(c.robot);
  if (it == actions_.end()) {
    it =
        actions_.emplace(c.robot, ctx_.MakeWriter(dds::kActionTopic, dds::kOperatorStrength)).first;
  }
  wire::Action a;
  a.agent_id = c.robot;
  a.episode = scene_.episode;
  a.frame = scene_.frame;
  a.action_index = -1;
  a.target_x_mm = c.target.x();
  a.target_y_mm = c.target.y();
  a.actuators = c.actuators;
  a.stamp_ns = dds::StampNowNs();
  it->second.Write(a);
}

void TeleopNode::PublishSelected() {
  const int id = op_.selected();
  if (id == 0) return;
  const auto pose = scene_.robots.find(id);
  if (pose == scene_.robots.end()) return;  // the display shows "(no pose yet)"
  if (const auto c = op_.CommandFor(pose->second.position, flags_.period_s)) Publish(*c);
}

void TeleopNode::Apply(const Reaction& r) {
  Say(bus_.Describe(r));
  if (r.released) {
    const auto pose = scene_.robots.find(*r.released);
    if (pose != scene_.robots.end() && actions_.count(*r.released) != 0) {
      Publish({*r.released, pose->second.position, op_.actuators(*r.released)});
    }
    actions_.erase(*r.released);  // deleting the writer hands the robot back
  }
  bus_.Send(r.requests);
  quit_ =
      quit_ || std::find(r.requests.begin(), r.requests.end(), Request::kQuit) != r.requests.end();
}

void TeleopNode::PollBus() {
  for (auto& s : poses_.Take()) {
    if (!s.info.valid) continue;
    const wire::Pose& p = s.data;
    if (!std::isfinite(p.x_mm) || !std::isfinite(p.y_mm)) continue;
    const Pose2 pose{Vec2(p.x_mm, p.y_mm), p.theta_rad};
    if (p.kind == wire::EntityKind::kInsect) {
      scene_.beetle = pose;
    } else {
      scene_.robots[p.entity_id] = pose;
    }
  }
  for (auto& s : frames_.Take()) {
    if (!s.info.valid) continue;
    scene_.episode = s.data.episode;
    scene_.frame = s.data.number;
    scene_.episode_running = !s.data.terminated && !s.data.truncated;
  }
  for (auto& s : estops_in_.Take()) {
    if (s.info.valid) {
      estop_sources_[s.data.source_id] = s.data.engaged;
    } else if (s.info.instance_state != dds::InstanceState::kAlive) {
      estop_sources_.erase(s.data.source_id);
    }
  }
  for (auto& s : telemetry_.Take()) {
    if (s.info.valid) scene_.bridge_stops[s.data.robot_id] = s.data.stop_detail;
  }
  scene_.operator_readers = static_cast<int>(bus_.operator_readers());
  scene_.estop_sources.clear();
  for (const auto& [source, engaged] : estop_sources_) {
    if (engaged) scene_.estop_sources.push_back(source);
  }
}

void TeleopNode::Draw() {
  const std::vector<std::string> lines = StatusLines(op_, scene_, TerminalWidth());
  std::string out;
  if (ansi_) {
    if (drawn_lines_ > 0) out += "\x1b[" + std::to_string(drawn_lines_) + "F";
    for (const auto& l : lines) out += "\x1b[2K" + l + "\r\n";
    drawn_lines_ = lines.size();
  } else if (lines.back() != printed_) {
    out = lines.back() + "\n";  // not a terminal: each new message once
    printed_ = lines.back();
  }
  WriteAll(STDOUT_FILENO, out);
}

int TeleopNode::Run() {
  RawTerminal terminal(STDIN_FILENO);
  ctx_.log().info("teleop ready: {} robots, {} for the keys", op_.settings().robots, "h");
  scene_.message = "press h for the keys, 1..9 / 0 / Tab to select a robot";
  auto last_publish = Clock::now();
  auto last_draw = Clock::time_point{};
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(flags_.period_s));
  while (!ctx_.StopRequested() && !quit_) {
    pollfd fd{STDIN_FILENO, POLLIN, 0};
    const int rc = poll(&fd, 1, 50);
    std::vector<Key> keys;
    if (rc > 0) {
      char buf[256];
      const ssize_t n = read(STDIN_FILENO, buf, sizeof buf);
      if (n > 0) {
        keys = decoder_.Feed(std::string_view(buf, static_cast<std::size_t>(n)));
      } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        Say(std::string("the terminal closed (") +
            (n == 0 ? "end of input" : std::strerror(errno)) + "): quitting");
        quit_ = true;
      }
    } else if (rc == 0) {
      keys = decoder_.Flush();
    }
    PollBus();
    bool changed = !keys.empty();
    for (const Key& k : keys) Apply(op_.Handle(k));
    const auto now = Clock::now();
    if (changed || now - last_publish >= period) {
      PublishSelected();
      last_publish = now;
    }
    if (changed || now - last_draw >= std::chrono::milliseconds(200)) {
      Draw();
      last_draw = now;
    }
  }
  // The robot under control holds where it is; the writers go with the node, so the learners
  // get their robots back.
  op_.Handle({KeyKind::kChar, ' ', " "});
  PublishSelected();
  Draw();
  return 0;
}

}  // namespace brids::teleop
