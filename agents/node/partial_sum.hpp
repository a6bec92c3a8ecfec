// Per-host partial sums of Q-tables (sharing.partial_sums, issue 19): a process hosting several
// learners sends one sum of their tables instead of each table, and the coordinator adds the
// partials (coordinator::MergeWithPartials). Only for the strategies whose merge is a function
// of such sums and of nothing the coordinator alone knows:
//   equal            merged = sum_i Q_i / N                    (values)
//   visit_weighted   merged = sum_i n_i Q_i / sum_i n_i per (s, a), the mean sum_i Q_i / N
//                    where nobody visited                       (visit_values, visits, values)
// with each source's total visits kept (its weight in the record). score_weighted needs the
// coordinator's fuzzy expertise scores, wss and none a table per learner: they stay per learner.
// A plain library (no DDS); its wire form: partial_sum_wire.hpp.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agents/learning/q_table.hpp"

namespace brids::agents {

enum class PartialKind { kEqual, kVisitWeighted };

// The kind of partial sum of sharing strategy 'strategy'; nullopt when it has none.
std::optional<PartialKind> PartialKindOf(const std::string& strategy);

struct PartialSum {
  std::uint32_t episode = 0;
  PartialKind kind = PartialKind::kEqual;
  std::vector<std::uint32_t> source_ids;  // ascending, no duplicates
  std::vector<double> source_visits;      // source_visits[i]: total visits of source_ids[i]
  QTable::Values values;                  // sum_i Q_i
  QTable::Values visit_values;            // kVisitWeighted: sum_i n_i Q_i (else empty)
  QTable::Values visits;                  // kVisitWeighted: sum_i n_i (else empty)
};

// The partial sum of 'sources' (learner id, its table; any order: summed in id order). Throws
// std::invalid_argument when empty, for a duplicate id or tables of different shapes.
PartialSum SumOf(PartialKind kind, std::uint32_t episode,
                 std::vector<std::pair<std::uint32_t, const QTable*>> sources);

// The label (writer user data) of the writer of a partial sum of 'sources': only a writer so
// labelled counts for them at the coordinator (as only agent N's labelled writers count for N).
std::string PartialSumLabel(const std::vector<std::uint32_t>& sources);

}  // namespace brids::agents
