// brids_teleop: the human operator's keyboard console as a DDS participant (thesis fig. 4.19).
//
// Puts its terminal (stdin) in raw mode, decodes keys (agents/teleop/keys.hpp), runs the
// operator state machine (operator.hpp) and publishes:
//   brids/action    for the selected robot, every --period-s: an explicit target
//                   (action_index -1) and the actuator flags, with ownership strength
//                   dds::kOperatorStrength (above the learners' and the formation's), so the
//                   operator overrides them. One writer per robot taken over; releasing a
//                   robot (r, or selecting another) publishes one hold and deletes that
//                   writer, and the robot's learner owns it again.
//   brids/operator  START_EPISODE (s), ABORT_EPISODE (a), CLEAR_ESTOP (c)
//   brids/estop     engaged (e) / released (c), keyed by --source-id
// and redraws a few status lines (selected robot, speed, actuators, live poses of robots and
// beetle from brids/pose, the episode from brids/frame, e-stops on the bus, the last message).
// Without a terminal on stdin it exits 2 with a one-line message. The terminal is restored
// on every way out: q / Ctrl-C / Ctrl-D, SIGINT/SIGTERM, an error.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "agents/teleop/keys.hpp"
#include "agents/teleop/operator.hpp"
#include "agents/teleop/operator_bus.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::teleop {

class TeleopNode {
 public:
  static constexpr std::string_view kKind = "teleop";
  struct Flags {
    int robot = 0;
    int source_id = 200;
    double period_s = 0.1;
    int speed = 5;
  };
  static void AddFlags(CLI::App& app, Flags& f);

  TeleopNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  void Apply(const Reaction& r);
  void PollBus();
  void Publish(const Command& c);
  void PublishSelected();
  void Say(const std::string& message);
  void Draw();

  dds::NodeContext& ctx_;
  Flags flags_;
  Operator op_;
  KeyDecoder decoder_;
  dds::Reader<wire::Pose> poses_;
  dds::Reader<wire::Frame> frames_;
  dds::Reader<wire::EStop> estops_in_;
  dds::Reader<wire::Telemetry> telemetry_;
  OperatorBus bus_;                                   // brids/estop and brids/operator
  std::map<int, dds::Writer<wire::Action>> actions_;  // robots taken over
  std::map<int, bool> estop_sources_;
  Scene scene_;
  bool quit_ = false;
  bool ansi_ = false;
  std::size_t drawn_lines_ = 0;
  std::string printed_;  // the last line printed when stdout is not a terminal
};

}  // namespace brids::teleop
