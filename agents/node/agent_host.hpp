// The brids_agent process: one learner (--agent-id N), or several (--agent-ids 1-50, 1,3,5-7),
// each an AgentNode with its own DDS participant, topics, checkpoint and rejoin behaviour, as
// if it ran alone. The learners share the process's Cyclone domain (its network threads) and
// run one thread each; the process's own participant (the host) holds no endpoint. A signal
// stops every learner; a learner that stops alone (another process has its id) leaves the
// others running. Killing the process loses all its learners at once, which the simulator
// and the coordinator see as that many agents gone (each learner's own writers lose
// liveliness), and restarted it rejoins them all as after any agent's crash.
//
// Actions: the process has ONE brids/action writer for all its learners (ActionBatch,
// action_batch.hpp: on the host's participant, labelled dds::AgentsLabel(ids), e.g. "agents
// 1-3"), and batches its writes (kBatchWrites): the actions its learners decide for one frame on
// the receive thread leave together, one datagram per reader, once every learner running the
// episode has written or passed; every other write (and every other writer of the process:
// statistics, tables, partial sums) is sent at once. Each learner keeps its own participant
// and its other writers (the coordinator's view of it, its duplicate-id check).
//
// With DDS Security (security.enabled) each learner needs its own identity, which one
// process's domain cannot hold: several ids are refused (exit 2).
//
// Partial sums (sharing.partial_sums, equal or visit_weighted sharing, several learners): at
// an episode's end each learner hands its table to the host instead of writing brids/qtable
// (it still writes its own statistics); once every learner of the host that the episode's
// START lists and that still runs has done so, the host writes ONE brids/qtable_partial
// (agents::SumOf) from its own participant, on a writer labelled with its sources
// (agents::PartialSumLabel: only such a writer counts for them at the coordinator). A learner that
// never finishes the episode holds the partial back; the coordinator then records the host's
// learners absent after runtime.collect_timeout_s (coordinator/episode_collection.hpp has the
// rule), never waits longer.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "agents/node/action_batch.hpp"
#include "agents/node/agent_node.hpp"
#include "agents/node/partial_sum.hpp"
#include "idl/dds/node_runtime.hpp"

namespace brids::agents {

class AgentHost {
 public:
  static constexpr std::string_view kKind = "agent";
  // ActionBatch's writer queues until it flushes; every other writer sends at once (MakeWriter).
  static constexpr bool kBatchWrites = true;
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
  // A learner's table at the end of 'episode' (any learner's thread).
  void Deliver(std::int32_t id, std::uint32_t episode, const QTable& table);
  // Writes the partial sums that are complete (mutex_ held).
  void PublishComplete();
  // Notes the STARTs (which of this host's learners take part in each episode).
  void TakeStarts();

  dds::NodeContext& ctx_;
  std::vector<std::unique_ptr<dds::NodeContext>> contexts_;  // several ids: one per learner
  std::unique_ptr<ActionBatch> actions_;                     // before the learners: they use it
  std::vector<std::unique_ptr<AgentNode>> learners_;
  std::vector<std::int32_t> ids_;
  // sharing.partial_sums:
  std::optional<PartialKind> partial_kind_;
  // One writer per set of sources, labelled PartialSumLabel(sources) (all of this host's
  // learners, unless one is not listed in a START or has stopped).
  std::map<std::string, dds::Writer<wire::PartialQTable>> partial_writers_;
  std::optional<dds::Reader<wire::EpisodeControl>> control_;
  std::mutex mutex_;
  std::map<std::uint32_t, std::set<std::int32_t>> taking_part_;      // episode -> ours in START
  std::map<std::uint32_t, std::map<std::int32_t, QTable>> pending_;  // episode -> tables in
  std::set<std::int32_t> running_;                                   // learners still running
  std::uint32_t published_ = 0;                                      // newest episode written
};

}  // namespace brids::agents
