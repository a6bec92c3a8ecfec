// What brids_launch starts: the launch list of the deployment config (runtime.launch),
// filtered by --only, turned into child specifications. Pure: no processes here.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl/config/brids_config.pb.h"

namespace brids::launcher {

struct ChildSpec {
  std::string label;              // "agent:2", "simulator", "coordinator"
  std::vector<std::string> argv;  // argv[0] is the program (absolute, or looked up in PATH)
  config::RestartPolicy restart;
  bool essential = false;  // the run cannot go on without it: given up, the run ends (exit 1)
  bool exit_ends_run = false;
  // Non-empty: the run needs at least one child of this group ("agent": every agent process of
  // the plan); when the last one still running or due to restart is given up, the run ends.
  std::string needed_group;
  // The lockstep frame's path and the rest (supervisor.hpp "Start order"). Non-empty: the line
  // (a substring) by which this child says it is up, on stderr (dds::kNodeUpLine: its DDS domain
  // exists, so its participant index and ports are taken).
  std::string up_line;
  // Started only once every child with an up_line is up or has exited (or kFramePathStartup has
  // passed): the coordinator and the observers, off the frame's path.
  bool after_frame_path = false;
};

struct PlanInputs {
  std::filesystem::path config_file;   // passed to every node as --config (absolute)
  std::vector<std::string> overrides;  // passed through as --set, in order
  std::filesystem::path bin_dir;       // where brids_<kind> executables live
  std::vector<std::string> only;       // "agent:2", "agent", "simulator,coordinator"; empty = all
};

// Thrown for an --only selector that names nothing in the launch list, or an empty plan.
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Builds the children of 'config' (its runtime.launch list). A node of kind K runs
// <bin_dir>/brids_K --config FILE [--set X]... --node-name <label> [--agent-id N] <args...>;
// every entry's processes get ids first_id .. first_id+count-1 (agents: count 0 =
// episode.agents, and the id as --agent-id) and "{id}" in an argument becomes that id; agents
// are labelled "agent:N", other kinds "K:N" when count > 1 or first_id is set (one emulator per
// robot: "epuck_emulator:2"), else "K"; a node with 'program' runs program <args...> only.
// Agents form the needed group "agent" (the run needs at least one of them). The nodes on the
// lockstep frame's path (simulator, agent, tracker, bridge, replay, teleop, formation) get
// up_line = dds::kNodeUpLine; the coordinator, viewer, web and recorder are after_frame_path;
// a 'program' node is neither.
// Throws PlanError (also for two processes with one label).
std::vector<ChildSpec> BuildPlan(const config::Config& config, const PlanInputs& inputs);

}  // namespace brids::launcher
