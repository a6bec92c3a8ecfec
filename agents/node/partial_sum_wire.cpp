#include "agents/node/partial_sum_wire.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "agents/node/learning_wire.hpp"

namespace brids::agents {

namespace {

std::vector<double> Flat(const QTable::Values& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace

wire::PartialQTable ToWire(const PartialSum& p, const std::string& strategy) {
  wire::PartialQTable w;
  w.first_source_id = p.source_ids.empty() ? 0 : static_cast<std::int32_t>(p.source_ids.front());
  w.episode = p.episode;
  w.strategy = strategy;
  for (const auto id : p.source_ids) w.source_ids.push_back(static_cast<std::int32_t>(id));
  w.source_visits = p.source_visits;
  w.n_states = static_cast<std::uint32_t>(p.values.rows());
  w.n_actions = static_cast<std::uint32_t>(p.values.cols());
  w.values = Flat(p.values);
  w.visit_values = Flat(p.visit_values);
  w.visits = Flat(p.visits);
  return w;
}

PartialSum FromWire(const wire::PartialQTable& msg, PartialKind kind, std::uint32_t states,
                    std::uint32_t actions, std::uint32_t agents) {
  const std::string where = "partial sum from agent " + std::to_string(msg.first_source_id);
  if (PartialKindOf(msg.strategy) != kind) {
    throw std::invalid_argument(where + ": strategy '" + msg.strategy +
                                "' is not this run's sharing strategy");
  }
  if (msg.n_states != states || msg.n_actions != actions) {
    throw std::invalid_argument(where + ": " + std::to_string(msg.n_states) + "x" +
                                std::to_string(msg.n_actions) + ", expected " +
                                std::to_string(states) + "x" + std::to_string(actions));
  }
  if (msg.source_ids.empty() || msg.source_ids.front() != msg.first_source_id ||
      msg.source_visits.size() != msg.source_ids.size()) {
    throw std::invalid_argument(where + ": sources and their visits do not match its key");
  }
  PartialSum p;
  p.episode = msg.episode;
  p.kind = kind;
  for (std::size_t i = 0; i < msg.source_ids.size(); ++i) {
    const std::int32_t id = msg.source_ids[i];
    if (id < 1 || static_cast<std::uint32_t>(id) > agents ||
        (i > 0 && id <= msg.source_ids[i - 1])) {
      throw std::invalid_argument(where + ": source " + std::to_string(id) +
                                  " is not in this deployment or out of order");
    }
    if (!std::isfinite(msg.source_visits[i]) || msg.source_visits[i] < 0) {
      throw std::invalid_argument(where + ": source " + std::to_string(id) +
                                  " has an invalid visit total");
    }
    p.source_ids.push_back(static_cast<std::uint32_t>(id));
  }
  p.source_visits = msg.source_visits;
  const std::int32_t id = msg.first_source_id;
  p.values = CheckedValues("partial sum (values)", id, msg.values, states, actions);
  if (kind == PartialKind::kVisitWeighted) {
    p.visit_values = CheckedValues("partial sum (visit_values)", id, msg.visit_values, states,
                                   actions);
    p.visits = CheckedValues("partial sum (visits)", id, msg.visits, states, actions);
  }
  return p;
}

}  // namespace brids::agents
