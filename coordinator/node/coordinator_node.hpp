// The coordinator node (lockstep training, DESIGN.md): waits until every agent of the
// deployment is on the bus, then for each episode n publishes START n with its seed, waits for
// the episode's final brids/frame (its outcome) and every agent's brids/qtable and
// brids/episode_stats, scores and merges through EpisodeCoordinator (the in-process runner's
// code), publishes each learner's brids/qtable_merged and the brids/episode_record. After the
// last episode it prints the per-episode table, writes the CSV (--out) and exits 0.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <optional>

#include "coordinator/coordinator.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::coordinator {

class CoordinatorNode {
 public:
  static constexpr std::string_view kKind = "coordinator";
  struct Flags {
    std::string out_dir;
    bool quiet = false;
  };
  static void AddFlags(CLI::App& app, Flags& f);

  CoordinatorNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  bool WaitForAgents();
  // Collects the episode's outcome and contributions; false if stopped first.
  bool CollectEpisode(std::uint32_t episode);
  void Publish(std::uint32_t episode, const EpisodeCoordinator::Outcome& out);

  dds::NodeContext& ctx_;
  Flags flags_;
  std::string out_dir_;
  EpisodeCoordinator coordinator_;
  std::uint32_t agents_;
  std::uint32_t states_;
  std::uint32_t actions_;
  dds::Writer<wire::EpisodeControl> control_;
  dds::Writer<wire::MergedQTable> merged_;
  dds::Writer<wire::EpisodeRecord> records_;
  dds::Reader<wire::Frame> frames_;
  dds::Reader<wire::EpisodeStats> stats_;
  dds::Reader<wire::QTable> tables_;
  dds::WaitSet waitset_;

  std::optional<wire::Frame> final_frame_;
  std::map<std::int32_t, agents::EpisodeStats> episode_stats_;
  std::map<std::int32_t, agents::QTable> episode_tables_;
  std::vector<EpisodeRecord> records_done_;
  std::uint64_t rejected_ = 0;
};

}  // namespace brids::coordinator
