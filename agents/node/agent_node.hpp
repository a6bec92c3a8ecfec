// The agent node: one learner as its own DDS participant (lockstep training, DESIGN.md).
//
// On brids/episode START n it adopts its merged table of episode n-1 (when that episode
// shared), then begins episode n. On each brids/frame k of the current episode it waits for
// frame k's poses of its robot and the insect, then either acts (brids/action for frame k)
// or, on the final frame, learns the last step and publishes brids/episode_stats and
// brids/qtable. It calls exactly the library code the in-process runner calls.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <set>

#include "agents/learning/learner.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::agents {

class AgentNode {
 public:
  static constexpr std::string_view kKind = "agent";
  struct Flags {
    int agent_id = 0;
  };
  static void AddFlags(CLI::App& app, Flags& f);

  AgentNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  void HandleControl();
  void HandleMerged();
  // Logs (once per writer) another process publishing statistics under this agent's id;
  // true when that process was first (past episode 0, or announced earlier): this one stops.
  bool CheckDuplicateId();
  // Tries to handle the pending frame; false while its poses have not all arrived.
  bool HandleFrame(const wire::Frame& f);
  std::optional<Observation> ObservationAt(std::uint32_t episode, std::uint32_t frame);

  dds::NodeContext& ctx_;
  std::int32_t id_;
  Learner learner_;
  Vec2 goal_;
  dds::Reader<wire::EpisodeControl> control_;
  dds::Reader<wire::Frame> frames_;
  dds::Reader<wire::Pose> poses_;
  dds::Reader<wire::MergedQTable> merged_;
  dds::Writer<wire::Action> actions_;
  dds::Writer<wire::EpisodeStats> stats_;
  dds::Writer<wire::QTable> tables_;
  dds::Reader<wire::EpisodeStats> all_stats_;  // every agent's: duplicate-id detection
  dds::WaitSet waitset_;

  std::uint32_t episode_ = 0;                  // current episode (0: none yet)
  std::optional<wire::EpisodeControl> start_;  // a START not yet begun
  std::optional<wire::MergedQTable> merged_table_;
  std::optional<wire::Frame> pending_frame_;
  std::uint32_t last_frame_ = 0;
  bool acted_in_episode_ = false;
  bool episode_done_ = true;
  std::uint64_t rejected_ = 0;
  std::set<dds_instance_handle_t> duplicates_;
  std::int64_t hello_ns_ = 0;
  std::optional<wire::EpisodeStats> last_stats_;  // the last statistics written  // when this
                                                  // process announced its id (system clock)
};

}  // namespace brids::agents
