#include "agents/learning/q_table.hpp"

#include <stdexcept>
#include <string>

namespace brids::agents {

QTable::QTable(std::uint32_t states, std::uint32_t actions, double initial_value)
    : q_(Values::Constant(states, actions, initial_value)), n_(Visits::Zero(states, actions)) {
  if (states == 0 || actions == 0) throw std::invalid_argument("Q-table needs states and actions");
}

std::uint32_t QTable::Greedy(std::uint32_t s, RandomStream& rng) const {
  const double best = MaxValue(s);
  std::uint32_t ties = 0;
  for (Eigen::Index a = 0; a < q_.cols(); ++a) ties += q_(s, a) == best ? 1 : 0;
  std::uint32_t pick = ties > 1 ? rng.Index(ties) : 0;
  for (Eigen::Index a = 0; a < q_.cols(); ++a) {
    if (q_(s, a) == best && pick-- == 0) return static_cast<std::uint32_t>(a);
  }
  return 0;  // unreachable: 'best' is one of the row's values
}

std::uint32_t QTable::GreedyFirst(std::uint32_t s) const {
  Eigen::Index best = 0;
  q_.row(s).maxCoeff(&best);
  return static_cast<std::uint32_t>(best);
}

double QTable::Update(std::uint32_t s, std::uint32_t a, double reward, std::uint32_t next_state,
                      double alpha, double gamma) {
  const double td = reward + gamma * MaxValue(next_state) - q_(s, a);
  q_(s, a) += alpha * td;
  ++n_(s, a);
  return td;
}

double QTable::UpdateTerminal(std::uint32_t s, std::uint32_t a, double reward, double alpha) {
  const double td = reward - q_(s, a);
  q_(s, a) += alpha * td;
  ++n_(s, a);
  return td;
}

void QTable::SetValues(const Values& values) {
  if (values.rows() != q_.rows() || values.cols() != q_.cols()) {
    throw std::invalid_argument("Q-table shape " + std::to_string(values.rows()) + "x" +
                                std::to_string(values.cols()) + " does not match " +
                                std::to_string(q_.rows()) + "x" + std::to_string(q_.cols()));
  }
  q_ = values;
}

void QTable::SetVisits(const Visits& visits) {
  if (visits.rows() != n_.rows() || visits.cols() != n_.cols()) {
    throw std::invalid_argument("visit table shape does not match the Q-table");
  }
  n_ = visits;
}

std::uint32_t EpsilonGreedy(const QTable& q, std::uint32_t s, double epsilon, RandomStream& rng) {
  if (rng.Uniform() < epsilon) return rng.Index(q.actions());
  return q.Greedy(s, rng);
}

}  // namespace brids::agents
