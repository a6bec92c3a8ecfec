// brids_epuck_emulator as a node: one emulated e-puck (EmulatorServer) that also joins the
// deployment's DDS domain through the node runtime and writes its robot's true pose on
// brids/robot_truth, so the "emulated real" deployment (deploy/config/emulated_real.pbtxt)
// runs end to end without robots: the world-only simulator takes the poses from there.
//
// The link it serves: --pty-link / --tcp-port / --board-link when given; otherwise the entry
// of bridge.robot with this --robot-id, so the emulator and the bridge read the device from
// one place: SERIAL -> a pty whose symlink is 'device' (resolved against the config file like
// the bridge resolves it), 'actuator_device' -> the board's pty, TCP -> 127.0.0.1:'port'
// (host must be loopback). --protocol defaults to that entry's protocol (EPUCK1_ASCII without
// one). The wheels integrate with the world's robot body (world.robot, sim::DiffDriveParams).
//
// Prints on stdout, one line each, flushed:
//   "pty <robot id> <slave path> <symlink>"   "board <robot id> <slave path> <symlink>"
//   "tcp <robot id> <port>"
//   "truth <robot id> <x mm> <y mm> <theta rad> <wheel left> <wheel right> <t ns>" every
//   --truth-period-ms (0 = never; t: std::chrono::steady_clock, CLOCK_MONOTONIC, at the read)
// and writes brids/robot_truth every --publish-period-ms (0 = never). Runs until SIGINT /
// SIGTERM (status 0); 2 for bad flags or a link the config cannot give.
#pragma once

#include <optional>
#include <string>

#include "bridge/emulator/emulator_server.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::bridge::emulator {

class EmulatorNode {
 public:
  static constexpr std::string_view kKind = "epuck_emulator";
  static constexpr std::string_view kExamples =
      "brids_epuck_emulator --robot-id 1 --pty-link /tmp/epuck1\n"
      "brids_epuck_emulator --robot-id 2 --protocol EPUCK2_WIFI --tcp-port 0\n"
      "brids_epuck_emulator --robot-id 1 --pty-link /tmp/epuck1 --garbage 0.01 --seed 3\n"
      "brids_epuck_emulator --config deploy/config/emulated_real.pbtxt --robot-id 2 --x 600 "
      "--y 723\n";
  struct Flags {
    EmulatorOptions options;
    std::string protocol;  // "" = the bridge.robot entry's, else EPUCK1_ASCII
    double x = 0, y = 0, theta = 0, delay_ms = 0;
    int truth_period_ms = 100;
    int publish_period_ms = 20;
  };
  static void AddFlags(CLI::App& app, Flags& flags);
  // Throws config::ConfigError for an unknown protocol or no link to serve.
  EmulatorNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  static EmulatorOptions Resolve(const dds::NodeContext& ctx, const Flags& flags);
  void PublishTruth();
  void PrintTruth();

  dds::NodeContext& ctx_;
  Flags flags_;
  EmulatorOptions options_;  // the flags resolved against the config
  EmulatorServer server_;
  dds::Writer<wire::Pose> truth_;
  dds::WaitSet waitset_;
};

}  // namespace brids::bridge::emulator
