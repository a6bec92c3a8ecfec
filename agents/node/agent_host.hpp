// The brids_agent process: one learner (--agent-id N), or several (--agent-ids 1-50, 1,3,5-7),
// each an AgentNode with its own DDS participant, topics, checkpoint and rejoin behaviour, as
// if it ran alone. The learners share the process's Cyclone domain (its network threads) and
// run one thread each; the process's own participant (the host) holds no endpoint. A signal
// stops every learner; a learner that stops alone (another process has its id) leaves the
// others running. Killing the process loses all its learners at once, which the simulator
// and the coordinator see as that many agents gone (each learner's own writers lose
// liveliness), and restarted it rejoins them all as after any agent's crash.
//
// With DDS Security (security.enabled) each learner needs its own identity, which one
// process's domain cannot hold: several ids are refused (exit 2).
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "agents/node/agent_node.hpp"
#include "idl/dds/node_runtime.hpp"

namespace brids::agents {

class AgentHost {
 public:
  static constexpr std::string_view kKind = "agent";
  static constexpr std::string_view kExamples =
      "brids_agent --config deploy/config/sim_local.pbtxt --agent-id 2\n"
      "brids_agent --config deploy/config/sim_local.pbtxt --agent-ids 1-3\n";
  struct Flags {
    int agent_id = 0;
    std::string agent_ids;  // "" = --agent-id
    std::string policy;
  };
  static void AddFlags(CLI::App& app, Flags& f);

  // Throws config::ConfigError for a missing or malformed id, an id outside the deployment,
  // or several ids with security enabled.
  AgentHost(dds::NodeContext& ctx, const Flags& flags);
  AgentHost(const AgentHost&) = delete;
  AgentHost& operator=(const AgentHost&) = delete;
  ~AgentHost();
  // One learner: its Run() on this thread. Several: each on its own thread until a stop or
  // until every one has returned; the first non-zero status, else 0.
  int Run();

 private:
  dds::NodeContext& ctx_;
  std::vector<std::unique_ptr<dds::NodeContext>> contexts_;  // several ids: one per learner
  std::vector<std::unique_ptr<AgentNode>> learners_;
};

}  // namespace brids::agents
