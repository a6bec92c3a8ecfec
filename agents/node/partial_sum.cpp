#include "agents/node/partial_sum.hpp"

#include <algorithm>
#include <stdexcept>

#include "idl/core/id_runs.hpp"

namespace brids::agents {

std::optional<PartialKind> PartialKindOf(const std::string& strategy) {
  if (strategy == "equal") return PartialKind::kEqual;
  if (strategy == "visit_weighted") return PartialKind::kVisitWeighted;
  return std::nullopt;
}

PartialSum SumOf(PartialKind kind, std::uint32_t episode,
                 std::vector<std::pair<std::uint32_t, const QTable*>> sources) {
  if (sources.empty()) throw std::invalid_argument("partial sum: no sources");
  std::sort(sources.begin(), sources.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  const auto rows = sources.front().second->states();
  const auto cols = sources.front().second->actions();
  PartialSum p;
  p.episode = episode;
  p.kind = kind;
  p.values = QTable::Values::Zero(rows, cols);
  if (kind == PartialKind::kVisitWeighted) {
    p.visit_values = QTable::Values::Zero(rows, cols);
    p.visits = QTable::Values::Zero(rows, cols);
  }
  for (const auto& [id, table] : sources) {
    if (!p.source_ids.empty() && p.source_ids.back() == id) {
      throw std::invalid_argument("partial sum: agent " + std::to_string(id) + " twice");
    }
    if (table->states() != rows || table->actions() != cols) {
      throw std::invalid_argument("partial sum: agent " + std::to_string(id) + " has a " +
                                  std::to_string(table->states()) + "x" +
                                  std::to_string(table->actions()) + " Q-table, expected " +
                                  std::to_string(rows) + "x" + std::to_string(cols));
    }
    p.source_ids.push_back(id);
    // The visit total exactly as the per-table merge computes it (the same expression).
    const QTable::Values n = table->visit_counts().cast<double>();
    p.source_visits.push_back(n.sum());
    p.values += table->values();
    if (kind == PartialKind::kVisitWeighted) {
      p.visit_values += n.cwiseProduct(table->values());
      p.visits += n;
    }
  }
  return p;
}

std::string PartialSumLabel(const std::vector<std::uint32_t>& sources) {
  return "partial sum of agents " + IdRuns({sources.begin(), sources.end()});
}

}  // namespace brids::agents
