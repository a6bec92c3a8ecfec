// Tabular action values Q(s, a) with visit counts, and the Q-learning update (thesis eq. 2.1):
//   Q(s,a) <- Q(s,a) + alpha * (r + gamma * max_a' Q(s',a') - Q(s,a)).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "idl/core/random_stream.hpp"

namespace brids::agents {

class QTable {
 public:
  using Values = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Visits = Eigen::Matrix<std::uint32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  QTable() = default;
  QTable(std::uint32_t states, std::uint32_t actions, double initial_value = 0.0);

  [[nodiscard]] std::uint32_t states() const { return static_cast<std::uint32_t>(q_.rows()); }
  [[nodiscard]] std::uint32_t actions() const { return static_cast<std::uint32_t>(q_.cols()); }

  [[nodiscard]] double at(std::uint32_t s, std::uint32_t a) const { return q_(s, a); }
  [[nodiscard]] std::uint32_t visits(std::uint32_t s, std::uint32_t a) const { return n_(s, a); }
  [[nodiscard]] double MaxValue(std::uint32_t s) const { return q_.row(s).maxCoeff(); }

  // A greedy action in 's'; ties are broken uniformly with 'rng' (with all-equal initial
  // values a fixed tie-break would bias every learner toward action 0).
  std::uint32_t Greedy(std::uint32_t s, RandomStream& rng) const;
  // The lowest-index greedy action (deterministic; for pictures and evaluation output).
  [[nodiscard]] std::uint32_t GreedyFirst(std::uint32_t s) const;

  // Eq. 2.1; counts the visit of (s, a). Returns the TD error.
  double Update(std::uint32_t s, std::uint32_t a, double reward, std::uint32_t next_state,
                double alpha, double gamma);
  // Terminal variant (no bootstrap), for an episode that ends on arrival.
  double UpdateTerminal(std::uint32_t s, std::uint32_t a, double reward, double alpha);

  // The pieces of an update, for learners that spread one TD error over several pairs
  // (eligibility traces) or replay experience without counting it as a visit.
  void Add(std::uint32_t s, std::uint32_t a, double amount) { q_(s, a) += amount; }
  void CountVisit(std::uint32_t s, std::uint32_t a) { ++n_(s, a); }

  [[nodiscard]] const Values& values() const { return q_; }
  [[nodiscard]] const Visits& visit_counts() const { return n_; }
  // Adopts merged values (shape must match; throws std::invalid_argument). Visits are kept.
  void SetValues(const Values& values);
  void SetVisits(const Visits& visits);

 private:
  Values q_;
  Visits n_;
};

// epsilon-greedy selection: with probability 'epsilon' a uniformly random action, else greedy.
std::uint32_t EpsilonGreedy(const QTable& q, std::uint32_t s, double epsilon, RandomStream& rng);

}  // namespace brids::agents
