// brids_formation: the G-I-S-T formation demo (thesis fig. 4.7/4.8) as a DDS participant.
//
// On every brids/frame whose poses of all robots (1..episode.agents) have arrived, it runs one
// period of the FormationController (agents/formation/formation.hpp) and publishes one
// explicit-target action per robot on brids/action (action_index -1) with ownership strength
// dds::kFormationStrength: above the learners' (10), below teleop's (100), so an operator
// can take any robot over. The beetle is kept clear of. It logs each letter's start, its
// forming (elapsed time and largest error) or its timeout, and exits 0 after --cycles cycles
// (0 = runs until stopped). Works the same on the free-running simulator (runtime.mode
// REAL_TIME) and through the bridge + tracker: it only reads poses and frames.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <optional>
#include <string>

#include "agents/formation/formation.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::formation {

class FormationNode {
 public:
  static constexpr std::string_view kKind = "formation";
  struct Flags {
    std::string letters = "GIST";
    unsigned cycles = 0;
    double tolerance_mm = 10;
    unsigned hold_frames = 10;
    double timeout_s = 90;
    double clearance_mm = 100;
    double height_mm = 0;  // 0 = two thirds of the arena height
  };
  static void AddFlags(CLI::App& app, Flags& f);

  FormationNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  // Runs one period on 'frame' if all its robot poses are in; false while some are missing.
  bool Step(const wire::Frame& frame);
  void Log(const Event& e);

  dds::NodeContext& ctx_;
  std::size_t robots_;
  FormationController controller_;
  dds::Reader<wire::Pose> poses_;
  dds::Reader<wire::Frame> frames_;
  dds::Writer<wire::Action> actions_;
  dds::WaitSet waitset_;
  std::map<std::int32_t, wire::Pose> latest_;  // by entity id
  std::optional<wire::Frame> pending_;
  std::uint64_t rejected_ = 0;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace brids::formation
