// Episode orchestration shared by the in-process runner and the coordinator node: episode
// seeds, the sharing schedule, scoring every learner's expertise and merging their tables
// (thesis table 3.3, step 2.3).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coordinator/expertise.hpp"
#include "coordinator/merge.hpp"
#include "idl/config/config_loader.hpp"

namespace brids::coordinator {

struct AgentOutcome {
  std::uint32_t agent_id = 0;
  agents::EpisodeStats stats;
  double score = 0.0;   // fuzzy expertise score in [0, 1]
  double weight = 0.0;  // this agent's weight in the merge (wss: the learner's own weight)
  // REAL_TIME: frames of the episode it had no fresh observation for (and did not act on),
  // and its remark on why its statistics are incomplete ("" when they are not).
  std::uint32_t unobserved_frames = 0;
  std::string remark{};
};

struct EpisodeRecord {
  std::uint32_t episode = 0;  // 1-based
  std::uint64_t seed = 0;     // the episode seed
  std::string strategy;
  std::optional<std::uint32_t> arrival_iteration;  // first iteration the insect was in the goal
  std::uint32_t iterations = 0;                    // iterations actually run
  double mean_goal_distance_mm = 0.0;              // over the trajectory (table 3.5)
  bool shared = false;                             // tables were merged after this episode
  std::vector<AgentOutcome> agents;                // the learners that completed it
  std::vector<std::uint32_t> absent_agent_ids;     // learners that did not (dead, restarted)
  std::vector<std::string> absent_reasons{};       // absent_reasons[i]: why absent_agent_ids[i]
  // LOCKSTEP attempts cut off by the loss of the simulator and run again from the episode's
  // start; every other field is of the last, complete attempt.
  std::uint32_t interrupted_attempts = 0;
};

class EpisodeCoordinator {
 public:
  // Loads the expertise FIS and the strategy; throws config::ConfigError (unknown strategy,
  // naming the config file) or fuzzy::FuzzyError (bad FIS).
  explicit EpisodeCoordinator(const config::LoadedConfig& cfg);

  [[nodiscard]] std::uint64_t EpisodeSeed(std::uint32_t episode) const;
  [[nodiscard]] bool SharesAfter(std::uint32_t episode) const;
  // sharing.every_iterations = K > 0: true after every K-th iteration (1-based) of an episode
  // that shares (SharesAfter), except its last ('iterations'), whose merge is the episode's.
  // Never with K = 0 (the thesis: once per episode).
  [[nodiscard]] bool SharesWithin(std::uint32_t episode, std::uint32_t iteration,
                                  std::uint32_t iterations) const;
  [[nodiscard]] std::uint32_t share_every() const { return every_; }
  [[nodiscard]] const MergeStrategy& strategy() const { return *strategy_; }
  [[nodiscard]] const ExpertiseScorer& scorer() const { return scorer_; }

  struct Outcome {
    std::vector<AgentOutcome> agents;  // in contribution order
    std::vector<MergedTable> merged;   // empty when this episode does not share
  };
  // Scores every contribution (its 'score' field is filled in here) and, when the schedule
  // says so, merges. Contributions must be in agent-id order. Also the merges within an
  // episode (SharesWithin), with the window's statistics (SharingWindow).
  // 'partials' (sharing.partial_sums): hosts' sums of the tables of contributions whose table
  // is nullptr; then the merge is MergeWithPartials (one shared table), else the strategy's.
  Outcome FinishEpisode(std::uint32_t episode, std::vector<Contribution> contributions,
                        const std::vector<agents::PartialSum>& partials = {}) const;

 private:
  std::uint64_t run_seed_;
  std::uint32_t period_;
  std::uint32_t every_;  // sharing.every_iterations
  ExpertiseScorer scorer_;
  std::unique_ptr<MergeStrategy> strategy_;
};

}  // namespace brids::coordinator
