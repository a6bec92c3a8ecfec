#include "agents/learning/q_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace brids::agents {
namespace {

TEST(QTable, UpdateFollowsEquation21) {
  QTable q(4, 3, 0.0);
  q.SetValues((QTable::Values(4, 3) << 0, 0, 0, 0.5, 2.0, -1.0, 0, 0, 0, 0, 0, 0).finished());
  // Q(0,1) <- 0 + 0.5 * (1 + 0.8 * max(0.5, 2, -1) - 0) = 0.5 * 2.6 = 1.3
  const double td = q.Update(0, 1, 1.0, 1, 0.5, 0.8);
  EXPECT_DOUBLE_EQ(td, 2.6);
  EXPECT_DOUBLE_EQ(q.at(0, 1), 1.3);
  EXPECT_EQ(q.visits(0, 1), 1u);
  // Again: 1.3 + 0.5 * (-1 + 0.8 * 2 - 1.3) = 1.3 - 0.35 = 0.95
  q.Update(0, 1, -1.0, 1, 0.5, 0.8);
  EXPECT_DOUBLE_EQ(q.at(0, 1), 0.95);
  EXPECT_EQ(q.visits(0, 1), 2u);
  EXPECT_EQ(q.visits(0, 0), 0u);
}

TEST(QTable, SelfLoopUsesTheValueBeforeTheUpdate) {
  QTable q(1, 2, 1.0);
  // target = 0 + 0.9 * max(1, 1) = 0.9 -> Q = 1 + 0.1 * (0.9 - 1) = 0.99
  q.Update(0, 0, 0.0, 0, 0.1, 0.9);
  EXPECT_DOUBLE_EQ(q.at(0, 0), 0.99);
}

TEST(QTable, TerminalUpdateDoesNotBootstrap) {
  QTable q(2, 2, 5.0);
  q.UpdateTerminal(0, 0, 1.0, 0.5);
  EXPECT_DOUBLE_EQ(q.at(0, 0), 3.0);
}

TEST(QTable, OptimisticInitialValue) {
  const QTable q(640, 9, 0.7);
  EXPECT_EQ(q.states(), 640u);
  EXPECT_EQ(q.actions(), 9u);
  EXPECT_DOUBLE_EQ(q.values().minCoeff(), 0.7);
  EXPECT_DOUBLE_EQ(q.values().maxCoeff(), 0.7);
}

TEST(QTable, GreedyBreaksTiesUniformly) {
  QTable q(1, 4, 0.0);
  q.SetValues((QTable::Values(1, 4) << 1.0, 0.0, 1.0, 1.0).finished());
  RandomStream rng(3, "ties");
  std::vector<int> counts(4, 0);
  const int n = 30000;
  for (int i = 0; i < n; ++i) ++counts[q.Greedy(0, rng)];
  EXPECT_EQ(counts[1], 0);
  for (int a : {0, 2, 3}) EXPECT_NEAR(counts[a], n / 3.0, 5 * std::sqrt(n * (1 / 3.0) * (2 / 3.0)));
  EXPECT_EQ(q.GreedyFirst(0), 0u);
}

TEST(QTable, EpsilonGreedyStatistics) {
  // One clearly best action among 8: P(best) = (1 - eps) + eps / 8.
  QTable q(1, 8, 0.0);
  QTable::Values v = QTable::Values::Zero(1, 8);
  v(0, 5) = 1.0;
  q.SetValues(v);
  for (double eps : {0.0, 0.1, 0.3, 1.0}) {
    RandomStream rng(11, "eps");
    const int n = 40000;
    int best = 0;
    int other = 0;
    for (int i = 0; i < n; ++i) {
      const auto a = EpsilonGreedy(q, 0, eps, rng);
      ASSERT_LT(a, 8u);
      (a == 5 ? best : other) += 1;
    }
    const double p = (1 - eps) + eps / 8;
    const double sd = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(best, n * p, 5 * sd + 1) << "eps=" << eps;
    EXPECT_EQ(best + other, n);
  }
}

TEST(QTable, AdoptingATableOfTheWrongShapeIsRefused) {
  QTable q(640, 8);
  EXPECT_THROW(q.SetValues(QTable::Values::Zero(640, 9)), std::invalid_argument);
  EXPECT_THROW(q.SetValues(QTable::Values::Zero(64, 8)), std::invalid_argument);
  EXPECT_THROW(q.SetVisits(QTable::Visits::Zero(1, 8)), std::invalid_argument);
  EXPECT_THROW(QTable(0, 8), std::invalid_argument);
}

}  // namespace
}  // namespace brids::agents
