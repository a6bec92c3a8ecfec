// Knowledge sharing after an episode: every learner contributes its Q-table, and each learner
// receives a merged table (a merge per learner, because weighted strategy sharing gives each
// its own). Strategies are chosen by name (config sharing.strategy):
//   none            each keeps its own table
//   equal           eq. 3.5: the plain mean
//   score_weighted  eq. 3.4: weights w_i / sum w (fuzzy expertise scores)
//   wss             eq. 2.12 with an expertness measure of table 2.1 (Normal, Absolute,
//                   Positive, Negative, Certainty), whole table as one "part"
//   visit_weighted  per (s, a): sum n_i Q_i / sum n_i (the mean where nobody visited)
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agents/learning/learner.hpp"
#include "agents/learning/q_table.hpp"
#include "agents/node/partial_sum.hpp"
#include "idl/config/coordination.pb.h"

namespace brids::coordinator {

// One learner's contribution.
struct Contribution {
  std::uint32_t agent_id;
  const agents::QTable* table;  // not owned
  agents::EpisodeStats stats;
  double score;  // fuzzy expertise score in [0, 1]
};

// What one learner receives.
struct MergedTable {
  std::uint32_t target_agent_id;
  agents::QTable::Values values;
  std::vector<std::uint32_t> source_ids;  // the contributors, in the order of 'weights'
  std::vector<double> weights;            // per source (visit_weighted: visit share overall)
};

class MergeStrategy {
 public:
  virtual ~MergeStrategy() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  // One merged table per contribution, in the same order. All tables must have one shape
  // (throws std::invalid_argument naming the agent otherwise).
  [[nodiscard]] virtual std::vector<MergedTable> Merge(
      const std::vector<Contribution>& in) const = 0;
  // True if Merge gives every learner the same table (values, source ids and weights), so a
  // node may publish it once for all of them.
  [[nodiscard]] virtual bool SameForAll() const { return false; }
};

// The shared merge (target 0) of 'flat' contributions (each its own table) and the hosts'
// 'partials' (sharing.partial_sums; every source in exactly one of them), for the strategies
// with a partial sum (agents::PartialKindOf: equal, visit_weighted). The same merge as
// MergeStrategy::Merge of every source's table, with the sums taken in another order: per
// cell |this - that| <= (N + 2) * DBL_EPSILON * max_i |Q_i(s, a)| (N sources; both are within
// about (N + 1) units of rounding of the exact value), and the weights are bit-identical.
// Source ids ascending. Throws std::invalid_argument for no sources, a source twice, a shape
// or kind that differs, or a strategy without partial sums.
MergedTable MergeWithPartials(const std::string& strategy, const std::vector<Contribution>& flat,
                              const std::vector<agents::PartialSum>& partials);

// The strategy called 'name'. Throws std::invalid_argument listing the known names.
std::unique_ptr<MergeStrategy> MakeMergeStrategy(const std::string& name,
                                                 const config::Sharing& sharing);
const std::vector<std::string>& KnownStrategies();

// For a process that merges after every episode (the coordinator node, a study; call once from
// main): keep freed heap memory instead of returning it to the kernel. A merge allocates and
// frees one table per learner (30 x 640x9: 1.4 MB); with glibc's default 128 KiB trim
// threshold the heap top was given back and faulted in again every time (3.7 ms of a 0.1 ms
// merge; ~30 % of a study's CPU time in the kernel). Peak memory is unchanged.
void KeepFreedHeap();

// Expertness e_i of table 2.1 for WSS.
double Expertness(config::Sharing::Expertness measure, const Contribution& c, double temperature);

// Eq. 2.12 weights of learner 'i' given every learner's expertness 'e'.
std::vector<double> WssWeights(const std::vector<double>& e, std::size_t i, double alpha);

}  // namespace brids::coordinator
