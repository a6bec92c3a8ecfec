#include "agents/node/learning_wire.hpp"

#include <cmath>
#include <stdexcept>

namespace brids::agents {
namespace {

[[noreturn]] void Reject(const std::string& what, std::int32_t id, const std::string& why) {
  throw std::invalid_argument(what + " from agent " + std::to_string(id) + ": " + why);
}

void CheckShape(const std::string& what, std::int32_t id, std::uint32_t n_states,
                std::uint32_t n_actions, std::size_t n_values, std::uint32_t states,
                std::uint32_t actions) {
  if (n_states != states || n_actions != actions) {
    Reject(what, id,
           "shape " + std::to_string(n_states) + "x" + std::to_string(n_actions) +
               " does not match this deployment's " + std::to_string(states) + "x" +
               std::to_string(actions));
  }
  if (n_values != static_cast<std::size_t>(states) * actions) {
    Reject(what, id,
           "has " + std::to_string(n_values) + " values for a " + std::to_string(states) + "x" +
               std::to_string(actions) + " table");
  }
}

QTable::Values ValuesOf(const std::string& what, std::int32_t id, const std::vector<double>& v,
                        std::uint32_t states, std::uint32_t actions) {
  QTable::Values out(states, actions);
  for (std::uint32_t s = 0; s < states; ++s) {
    for (std::uint32_t a = 0; a < actions; ++a) {
      const double x = v[static_cast<std::size_t>(s) * actions + a];
      if (!std::isfinite(x)) {
        Reject(what, id,
               "non-finite value at state " + std::to_string(s) + " action " + std::to_string(a));
      }
      out(s, a) = x;
    }
  }
  return out;
}

}  // namespace

wire::QTable ToWire(std::int32_t agent_id, std::uint32_t episode, const QTable& table) {
  wire::QTable m;
  m.agent_id = agent_id;
  m.episode = episode;
  m.n_states = table.states();
  m.n_actions = table.actions();
  m.values.assign(table.values().data(), table.values().data() + table.values().size());
  m.visits.assign(table.visit_counts().data(),
                  table.visit_counts().data() + table.visit_counts().size());
  return m;
}

wire::EpisodeStats ToWire(std::int32_t agent_id, std::uint32_t episode, const EpisodeStats& s) {
  wire::EpisodeStats m;
  m.agent_id = agent_id;
  m.episode = episode;
  m.iterations = s.iterations;
  m.avg_reward = s.average_reward();
  m.positive_fraction = s.positive_fraction();
  m.abs_avg_reward = s.abs_average_reward();
  m.reward_sum = s.sum_reward;
  m.abs_reward_sum = s.sum_abs_reward;
  m.positive_reward_sum = s.sum_positive;
  m.negative_reward_sum = s.sum_negative;
  return m;
}

QTable FromWire(const wire::QTable& msg, std::uint32_t states, std::uint32_t actions) {
  CheckShape("Q-table", msg.agent_id, msg.n_states, msg.n_actions, msg.values.size(), states,
             actions);
  if (msg.visits.size() != msg.values.size()) {
    Reject("Q-table", msg.agent_id,
           "has " + std::to_string(msg.visits.size()) + " visit counts for " +
               std::to_string(msg.values.size()) + " values");
  }
  QTable t(states, actions);
  t.SetValues(ValuesOf("Q-table", msg.agent_id, msg.values, states, actions));
  QTable::Visits n(states, actions);
  for (std::uint32_t s = 0; s < states; ++s) {
    for (std::uint32_t a = 0; a < actions; ++a)
      n(s, a) = msg.visits[static_cast<std::size_t>(s) * actions + a];
  }
  t.SetVisits(n);
  return t;
}

QTable::Values MergedValues(const wire::MergedQTable& msg, std::uint32_t states,
                            std::uint32_t actions) {
  CheckShape("merged Q-table", msg.target_agent_id, msg.n_states, msg.n_actions, msg.values.size(),
             states, actions);
  return ValuesOf("merged Q-table", msg.target_agent_id, msg.values, states, actions);
}

QTable::Values CheckedValues(const std::string& what, std::int32_t id, const std::vector<double>& v,
                             std::uint32_t states, std::uint32_t actions) {
  CheckShape(what, id, states, actions, v.size(), states, actions);
  return ValuesOf(what, id, v, states, actions);
}

EpisodeStats FromWire(const wire::EpisodeStats& msg) {
  for (double v : {msg.reward_sum, msg.abs_reward_sum, msg.positive_reward_sum,
                   msg.negative_reward_sum, msg.positive_fraction}) {
    if (!std::isfinite(v)) Reject("episode statistics", msg.agent_id, "non-finite value");
  }
  if (msg.positive_fraction < 0 || msg.positive_fraction > 1) {
    Reject("episode statistics", msg.agent_id, "positive_fraction outside [0, 1]");
  }
  EpisodeStats s;
  s.iterations = msg.iterations;
  s.sum_reward = msg.reward_sum;
  s.sum_abs_reward = msg.abs_reward_sum;
  s.sum_positive = msg.positive_reward_sum;
  s.sum_negative = msg.negative_reward_sum;
  s.nonnegative = static_cast<std::uint32_t>(std::llround(msg.positive_fraction * msg.iterations));
  return s;
}

}  // namespace brids::agents
