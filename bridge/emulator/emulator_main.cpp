// brids_epuck_emulator: one emulated e-puck (and optionally its actuator board) behind a pty
// and/or a 127.0.0.1 TCP port. Prints on stdout, one line each, flushed:
//   "pty <robot id> <slave path> <symlink>"   "board <robot id> <slave path> <symlink>"
//   "tcp <robot id> <port>"
//   "truth <robot id> <x mm> <y mm> <theta rad> <wheel left> <wheel right>" every
//   --truth-period-ms (the true pose; 0 = never)
// Runs until SIGINT / SIGTERM.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <thread>

#include "bridge/emulator/emulator_server.hpp"
#include "idl/config/command_line.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using brids::bridge::emulator::EmulatorOptions;
  EmulatorOptions o;
  std::string protocol = "EPUCK1_ASCII";
  double x = 0, y = 0, theta = 0, delay_ms = 0;
  int truth_ms = 100;
  CLI::App app("Emulated e-puck on a pseudo-terminal and/or a loopback TCP port");
  app.add_option("--robot-id", o.robot_id)->check(CLI::Range(1, 99));
  app.add_option(
      "--protocol", protocol,
      "EPUCK1_ASCII | EPUCK1_BINARY (same BTcom firmware) | EPUCK2_SERCOM_V2 | EPUCK2_WIFI");
  app.add_option("--pty-link", o.pty_link, "symlink to create for the robot's pty");
  app.add_option("--tcp-port", o.tcp_port, "listen on 127.0.0.1:PORT (0 = any free port)");
  app.add_option("--board-link", o.board_link, "symlink for the actuator board's pty");
  app.add_option("--x", x, "start x, mm");
  app.add_option("--y", y, "start y, mm");
  app.add_option("--theta", theta, "start heading, rad");
  app.add_option("--delay-ms", delay_ms, "reply delay")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--drop", o.drop_probability, "probability a reply byte is lost")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--garbage", o.garbage_probability, "probability of a garbage byte per reply byte")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--seed", o.seed, "seed of the fault stream");
  app.add_option("--truth-period-ms", truth_ms, "period of truth lines (0 = none)")
      ->check(CLI::Range(0, 60000));
  brids::config::SetHelpFooter(
      app,
      "brids_epuck_emulator --robot-id 1 --pty-link /tmp/epuck1\n"
      "brids_epuck_emulator --robot-id 2 --protocol EPUCK2_WIFI --tcp-port 0\n"
      "brids_epuck_emulator --robot-id 1 --pty-link /tmp/epuck1 --garbage 0.01 --seed 3",
      "0 stopped by SIGINT/SIGTERM; 1 runtime failure; 2 bad flags (one line).");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  brids::config::RobotLink::Protocol p;
  if (!brids::config::RobotLink::Protocol_Parse(protocol, &p)) {
    std::fprintf(stderr, "--protocol: unknown protocol '%s'\n", protocol.c_str());
    return 2;
  }
  o.protocol = p;
  o.start = brids::Pose2{{x, y}, theta};
  o.reply_delay_s = delay_ms / 1000.0;
  if (o.pty_link.empty() && o.tcp_port < 0) {
    std::fprintf(stderr, "give --pty-link and/or --tcp-port\n");
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    brids::bridge::emulator::EmulatorServer server(o);
    if (!o.pty_link.empty()) {
      std::printf("pty %d %s %s\n", o.robot_id, server.slave_path().c_str(), o.pty_link.c_str());
    }
    if (!o.board_link.empty()) {
      std::printf("board %d %s %s\n", o.robot_id, server.board_slave_path().c_str(),
                  o.board_link.c_str());
    }
    if (o.tcp_port >= 0) std::printf("tcp %d %d\n", o.robot_id, server.tcp_port());
    std::fflush(stdout);
    auto next = std::chrono::steady_clock::now();
    while (g_stop == 0) {
      std::this_thread::sleep_for(
          std::chrono::milliseconds(truth_ms > 0 ? std::min(truth_ms, 50) : 50));
      if (truth_ms > 0 && std::chrono::steady_clock::now() >= next) {
        next += std::chrono::milliseconds(truth_ms);
        const brids::Pose2 pose = server.true_pose();
        const auto [l, r] = server.wheel_speeds();
        std::printf("truth %d %.2f %.2f %.4f %d %d\n", o.robot_id, pose.position.x(),
                    pose.position.y(), pose.theta, l, r);
        std::fflush(stdout);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "brids_epuck_emulator: %s\n", e.what());
    return 1;
  }
  return 0;
}
