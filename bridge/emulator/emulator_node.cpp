#include "bridge/emulator/emulator_node.hpp"

#include <chrono>
#include <cstdio>

namespace brids::bridge::emulator {

namespace {

const config::RobotLink* LinkOf(const config::Bridge& bridge, int robot_id) {
  for (const config::RobotLink& link : bridge.robot()) {
    if (static_cast<int>(link.robot_id()) == robot_id) return &link;
  }
  return nullptr;
}

std::chrono::steady_clock::duration Millis(int ms) { return std::chrono::milliseconds(ms); }

}  // namespace

void EmulatorNode::AddFlags(CLI::App& app, Flags& f) {
  EmulatorOptions& o = f.options;
  app.add_option("--robot-id", o.robot_id)->check(CLI::Range(1, 99));
  app.add_option("--protocol", f.protocol,
                 "EPUCK1_ASCII | EPUCK1_BINARY (same BTcom firmware) | EPUCK2_SERCOM_V2 | "
                 "EPUCK2_WIFI (default: bridge.robot's for this id, else EPUCK1_ASCII)");
  app.add_option("--pty-link", o.pty_link, "symlink to create for the robot's pty");
  app.add_option("--tcp-port", o.tcp_port, "listen on 127.0.0.1:PORT (0 = any free port)");
  app.add_option("--board-link", o.board_link, "symlink for the actuator board's pty");
  app.add_option("--x", f.x, "start x, mm");
  app.add_option("--y", f.y, "start y, mm");
  app.add_option("--theta", f.theta, "start heading, rad");
  app.add_option("--delay-ms", f.delay_ms, "reply delay")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--drop", o.drop_probability, "probability a reply byte is lost")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--garbage", o.garbage_probability, "probability of a garbage byte per reply byte")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--seed", o.seed, "seed of the fault stream");
  app.add_option("--truth-period-ms", f.truth_period_ms, "period of truth lines (0 = none)")
      ->check(CLI::Range(0, 60000));
  app.add_option("--publish-period-ms", f.publish_period_ms,
                 "period of brids/robot_truth samples (0 = none)")
      ->check(CLI::Range(0, 60000));
  app.footer(
      "Without --pty-link and --tcp-port it serves the link of bridge.robot with this "
      "--robot-id (device -> pty symlink, actuator_device -> board pty, TCP -> 127.0.0.1:port).");
}

EmulatorOptions EmulatorNode::Resolve(const dds::NodeContext& ctx, const Flags& flags) {
  EmulatorOptions o = flags.options;
  o.params = sim::DiffDriveParams::FromConfig(ctx.config().world().robot());
  o.start = Pose2{{flags.x, flags.y}, flags.theta};
  o.reply_delay_s = flags.delay_ms / 1000.0;
  o.board_timeout_ms = ctx.config().bridge().board_timeout_ms();
  const std::string where = "bridge.robot[robot_id " + std::to_string(o.robot_id) + "]";
  const config::RobotLink* link = LinkOf(ctx.config().bridge(), o.robot_id);
  if (o.pty_link.empty() && o.tcp_port < 0) {
    if (link == nullptr) {
      throw config::ConfigError("give --pty-link and/or --tcp-port, or a config whose " + where +
                                " names the link");
    }
    if (link->kind() == config::RobotLink::TCP) {
      if (link->host() != "127.0.0.1" && link->host() != "localhost") {
        throw config::ConfigError(where + ".host: " + link->host() +
                                  ": an emulator listens on 127.0.0.1 only");
      }
      o.tcp_port = static_cast<int>(link->port());
    } else {
      if (link->device().empty())
        throw config::ConfigError(where + ": SERIAL link without a device");
      o.pty_link = ctx.loaded_config().Resolve(link->device()).string();
    }
    if (o.board_link.empty() && !link->actuator_device().empty()) {
      o.board_link = ctx.loaded_config().Resolve(link->actuator_device()).string();
    }
  }
  if (flags.protocol.empty()) {
    o.protocol = link != nullptr ? link->protocol() : config::RobotLink::EPUCK1_ASCII;
  } else if (!config::RobotLink::Protocol_Parse(flags.protocol, &o.protocol)) {
    throw config::ConfigError("--protocol: unknown protocol '" + flags.protocol + "'");
  }
  return o;
}

EmulatorNode::EmulatorNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      flags_(flags),
      options_(Resolve(ctx, flags)),
      server_(options_),
      truth_(ctx.MakeWriter(dds::kRobotTruthTopic)),
      waitset_(ctx.MakeWaitSet()) {}

void EmulatorNode::PublishTruth() {
  const Pose2 pose = server_.true_pose();
  wire::Pose p;
  p.entity_id = options_.robot_id;
  p.kind = wire::EntityKind::kRobot;
  p.x_mm = pose.position.x();
  p.y_mm = pose.position.y();
  p.theta_rad = pose.theta;
  p.stamp_ns = dds::StampNowNs();
  p.source = wire::PoseSource::kSim;
  truth_.Write(p);
}

void EmulatorNode::PrintTruth() {
  const Pose2 pose = server_.true_pose();
  const auto [l, r] = server_.wheel_speeds();
  const auto t = std::chrono::steady_clock::now().time_since_epoch();
  std::printf("truth %d %.2f %.2f %.4f %d %d %lld\n", options_.robot_id, pose.position.x(),
              pose.position.y(), pose.theta, l, r,
              static_cast<long long>(std::chrono::nanoseconds(t).count()));
  std::fflush(stdout);
}

int EmulatorNode::Run() {
  const EmulatorOptions& o = options_;
  if (!o.pty_link.empty()) {
    std::printf("pty %d %s %s\n", o.robot_id, server_.slave_path().c_str(), o.pty_link.c_str());
  }
  if (!o.board_link.empty()) {
    std::printf("board %d %s %s\n", o.robot_id, server_.board_slave_path().c_str(),
                o.board_link.c_str());
  }
  if (o.tcp_port >= 0) std::printf("tcp %d %d\n", o.robot_id, server_.tcp_port());
  std::fflush(stdout);
  ctx_.log().info("robot {} ({}) at ({:.1f}, {:.1f}) mm; brids/robot_truth every {} ms", o.robot_id,
                  config::RobotLink::Protocol_Name(o.protocol), o.start.position.x(),
                  o.start.position.y(), flags_.publish_period_ms);
  const auto idle = std::chrono::seconds(1);
  auto next_print = std::chrono::steady_clock::now();
  auto next_publish = next_print;
  while (!ctx_.StopRequested()) {
    const auto now = std::chrono::steady_clock::now();
    if (flags_.truth_period_ms > 0 && now >= next_print) {
      PrintTruth();
      next_print += Millis(flags_.truth_period_ms);
      if (next_print < now) next_print = now + Millis(flags_.truth_period_ms);
    }
    if (flags_.publish_period_ms > 0 && now >= next_publish) {
      PublishTruth();
      next_publish += Millis(flags_.publish_period_ms);
      if (next_publish < now) next_publish = now + Millis(flags_.publish_period_ms);
    }
    auto wake = now + idle;
    if (flags_.truth_period_ms > 0) wake = std::min(wake, next_print);
    if (flags_.publish_period_ms > 0) wake = std::min(wake, next_publish);
    waitset_.Wait(wake);
  }
  return 0;
}

}  // namespace brids::bridge::emulator
