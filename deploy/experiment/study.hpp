// Multi-seed studies of the thesis protocol (ch. 3.6, tables 3.4/3.5): every arm (a merge
// strategy with a reward kind, as config overrides) runs the whole protocol through
// InProcessRun on the SAME run seeds; reference policies (random moves, a hand-coded herder,
// the straight-line bound) run on the same episode seeds and insect model. Results are
// aggregated per arm and episode with 95 % Student-t intervals, and arms are compared pairwise
// on the same seeds (paired difference interval, Wilcoxon signed-rank).
//
// Determinism: a study is a pure function of (base config, arms, seeds); the per-(arm, seed)
// runs are independent and are written into fixed slots, so any number of worker threads gives
// bit-identical results. Each run builds its own learners and fuzzy engines (fuzzylite engines
// are not re-entrant), nothing is shared between threads but the read-only config.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "deploy/experiment/statistics.hpp"
#include "idl/config/config_loader.hpp"

namespace brids::deploy {

// One arm: a name and the "dotted.path=value" overrides applied on top of the base config.
struct Arm {
  std::string name;
  std::vector<std::string> overrides;
  bool reference = false;  // filled by reference policies, not by InProcessRun
};

// The thesis arms: every merge strategy (none, equal, score_weighted, wss with NORMAL and with
// CERTAINTY expertness, visit_weighted) with the fuzzy reward, and the same with the normal
// reward (names suffixed "/normal"; the fuzzy ones "/fuzzy").
std::vector<Arm> DefaultArms();

// One agent's part in one episode of a learned run: its fuzzy expertise score (table 3.2), its
// weight in the merge after the episode (the coordinator's; wss: the learner's own weight) and
// the reward statistics the score is computed from (eqs. 3.1-3.3).
struct AgentEpisode {
  std::uint32_t agent_id = 0;
  double score = 0.0;
  double weight = 0.0;
  double average_reward = 0.0;
  double positive_fraction = 0.0;
  double abs_average_reward = 0.0;
};

// The outcome of one episode of one run.
struct EpisodeOutcome {
  std::optional<std::uint32_t> arrival;  // first iteration within the arrival radius
  double mean_goal_distance_mm = 0.0;    // over the trajectory (table 3.5)
  double start_goal_distance_mm = 0.0;   // insect-goal distance at the episode start
  bool shared = false;                   // learned runs: tables were merged after it
  std::vector<AgentEpisode> agents;      // learned runs: in agent-id order; empty for references
};

// Per-iteration insect-goal distance of every episode of one run: [episode][iteration-1].
using DistanceTrace = std::vector<std::vector<double>>;

struct ArmRuns {
  Arm arm;
  // [seed index][episode index]
  std::vector<std::vector<EpisodeOutcome>> runs;
  // Mean over seeds of the per-iteration distance: [episode][iteration-1].
  DistanceTrace mean_distance;
};

struct StudyOptions {
  std::vector<std::uint64_t> seeds;
  unsigned jobs = 1;
  bool with_references = true;  // add the random, herder (or leader) and bound arms
};

// The suffix of a greedy evaluation arm: with learning.evaluation.greedy_after_episode every
// learned arm "A" is followed by "A@greedy", whose episode e is the greedy evaluation episode
// after training episode e (same seed and start state; its agents are empty).
inline constexpr const char* kGreedySuffix = "@greedy";

// A learner variant crossed with arms: every arm "stem/reward" becomes
// "stem/reward+NAME" with the variant's overrides appended. Parsed from
// "NAME:override;override;..." (ParseVariant throws config::ConfigError naming the text).
struct Variant {
  std::string name;
  std::vector<std::string> overrides;
};
Variant ParseVariant(const std::string& text);
std::vector<Arm> CrossVariants(const std::vector<Arm>& arms, const std::vector<Variant>& variants);

struct StudyResult {
  // learned arms in the given order (each followed by its "@greedy" arm with the greedy
  // evaluation option), then the references
  std::vector<ArmRuns> arms;
  std::uint32_t episodes = 0;
  std::uint32_t iterations = 0;
};

// Runs every arm on every seed. Throws config::ConfigError (bad override, naming the arm) or
// what InProcessRun throws.
StudyResult RunStudy(const config::LoadedConfig& base, const std::vector<Arm>& arms,
                     const StudyOptions& options);

// Reference policies -------------------------------------------------------------------------

// kHerder (REPEL model): robots drive the insect from behind on the goal line. kLeader (ODOR
// model; pushing a beetle that follows odor is no fair reference): every sprayer (world.agent
// sprays_odor) walks ahead of the beetle toward the goal, the other robots keep clear of it.
enum class ReferencePolicy { kRandom, kHerder, kLeader };

// The hand-coded reference of the world's insect model: kHerder for REPEL, kLeader for ODOR.
ReferencePolicy HandCodedReference(const config::World& world);
// Its arm name in a study: "herder" or "leader".
const char* ReferenceName(ReferencePolicy policy);

// Runs 'policy' for one episode with the simulator of 'cfg' reset with 'episode_seed' (the same
// start layout as the learners' episode with that seed); 'trace' gets the per-iteration
// insect-goal distance when given.
EpisodeOutcome RunReferenceEpisode(const config::LoadedConfig& cfg, ReferencePolicy policy,
                                   std::uint64_t episode_seed,
                                   std::vector<double>* trace = nullptr);

// The straight-line bound of an episode start: (insect-goal distance - arrival radius) /
// insect speed, rounded up. Nominal: the insect's step noise adds displacement, so a single
// episode can beat it by a few iterations, a mean over seeds cannot by more than that.
std::uint32_t StraightLineBound(double start_goal_distance_mm, const config::World& world);

// Aggregation --------------------------------------------------------------------------------

// Arrival iteration with non-arrivals counted as 'cap' (the thesis's iteration limit).
double ArrivalOrCap(const EpisodeOutcome& o, std::uint32_t cap);

struct EpisodeSummary {
  Interval arrival;   // non-arrivals counted as the iteration cap
  Interval distance;  // mean insect-goal distance over the trajectory
  double success_rate = 0.0;
};

// [episode index] summaries of one arm over its seeds.
std::vector<EpisodeSummary> Summarize(const ArmRuns& arm, std::uint32_t cap);

struct PairedComparison {
  std::string a, b;
  std::uint32_t episode = 0;  // 1-based
  Interval arrival_diff;      // a - b over the same seeds (negative: a arrives earlier)
  WilcoxonResult arrival_test;
  Interval distance_diff;
  WilcoxonResult distance_test;
};

PairedComparison Compare(const ArmRuns& a, const ArmRuns& b, std::uint32_t episode,
                         std::uint32_t cap);

// The seed list "first..first+count-1".
std::vector<std::uint64_t> SeedRange(std::uint64_t first, std::uint64_t count);

}  // namespace brids::deploy
