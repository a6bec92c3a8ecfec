#include "coordinator/merge.hpp"

#include <gtest/gtest.h>

namespace brids::coordinator {
namespace {

using agents::QTable;
using Values = QTable::Values;

QTable Table(std::initializer_list<double> v) {
  QTable t(2, 2);
  Values m(2, 2);
  auto it = v.begin();
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) m(r, c) = *it++;
  t.SetValues(m);
  return t;
}

struct Fixture {
  QTable q1 = Table({1, 2, 3, 4});
  QTable q2 = Table({0, 0, 6, -4});
  QTable q3 = Table({2, 4, 0, 3});
  std::vector<Contribution> in() const {
    return {{1, &q1, {}, 0.2}, {2, &q2, {}, 0.5}, {3, &q3, {}, 0.3}};
  }
};

config::Sharing Defaults() { return {}; }

TEST(Merge, NoneKeepsEachTable) {
  Fixture f;
  const auto out = MakeMergeStrategy("none", Defaults())->Merge(f.in());
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[1].values, f.q2.values());
  EXPECT_EQ(out[1].target_agent_id, 2u);
  EXPECT_EQ(out[1].weights, std::vector<double>{1.0});
}

TEST(Merge, EqualIsEquation35) {
  Fixture f;
  const auto out = MakeMergeStrategy("equal", Defaults())->Merge(f.in());
  ASSERT_EQ(out.size(), 3u);  // one merged table per learner, all equal
  // (1+0+2)/3, (2+0+4)/3, (3+6+0)/3, (4-4+3)/3
  const Values expected = (Values(2, 2) << 1.0, 2.0, 3.0, 1.0).finished();
  for (const auto& m : out) EXPECT_TRUE(m.values.isApprox(expected, 1e-12)) << m.values;
}

TEST(Merge, ScoreWeightedIsEquation34) {
  Fixture f;
  const auto out = MakeMergeStrategy("score_weighted", Defaults())->Merge(f.in());
  ASSERT_EQ(out.size(), 3u);
  // weights 0.2, 0.5, 0.3 (sum 1): Q(0,0) = 0.2*1 + 0 + 0.3*2 = 0.8; Q(0,1) = 0.4 + 1.2 = 1.6;
  // Q(1,0) = 0.6 + 3.0 + 0 = 3.6; Q(1,1) = 0.8 - 2.0 + 0.9 = -0.3
  const Values expected = (Values(2, 2) << 0.8, 1.6, 3.6, -0.3).finished();
  for (const auto& m : out) {
    EXPECT_TRUE(m.values.isApprox(expected, 1e-12)) << m.values;
    EXPECT_NEAR(m.weights[1], 0.5, 1e-12);
  }
}

TEST(Merge, ScoreWeightedNormalisesAndFallsBackToEqualForAllZeroScores) {
  Fixture f;
  auto in = f.in();
  for (auto& c : in) c.score *= 4;  // same proportions, not summing to 1
  const auto scaled = MakeMergeStrategy("score_weighted", Defaults())->Merge(in);
  EXPECT_TRUE(scaled[0].values.isApprox((Values(2, 2) << 0.8, 1.6, 3.6, -0.3).finished(), 1e-12));
  for (auto& c : in) c.score = 0;
  const auto zero = MakeMergeStrategy("score_weighted", Defaults())->Merge(in);
  const auto equal = MakeMergeStrategy("equal", Defaults())->Merge(in);
  EXPECT_TRUE(zero[0].values.isApprox(equal[0].values, 1e-12));
}

TEST(Merge, WssWeightsAreEquation212) {
  // e = {1, 4, 2}, alpha = 0.5.
  // learner 0: more expert are 1 (3) and 2 (1): W = {0.5, 0.5*3/4, 0.5*1/4}
  const auto w0 = WssWeights({1, 4, 2}, 0, 0.5);
  EXPECT_DOUBLE_EQ(w0[0], 0.5);
  EXPECT_DOUBLE_EQ(w0[1], 0.375);
  EXPECT_DOUBLE_EQ(w0[2], 0.125);
  // learner 1 is the most expert: keeps its own table.
  EXPECT_EQ(WssWeights({1, 4, 2}, 1, 0.5), (std::vector<double>{0, 1, 0}));
  // learner 2: only learner 1 is more expert.
  EXPECT_EQ(WssWeights({1, 4, 2}, 2, 0.5), (std::vector<double>{0, 0.5, 0.5}));
}

TEST(Merge, WssGivesEachLearnerItsOwnMerge) {
  Fixture f;
  auto in = f.in();
  in[0].stats.sum_reward = 1;
  in[1].stats.sum_reward = 4;
  in[2].stats.sum_reward = 2;
  config::Sharing s;
  s.set_wss_alpha(0.5);
  s.set_wss_expertness(config::Sharing::NORMAL);
  const auto out = MakeMergeStrategy("wss", s)->Merge(in);
  const Values expect0 = 0.5 * f.q1.values() + 0.375 * f.q2.values() + 0.125 * f.q3.values();
  EXPECT_TRUE(out[0].values.isApprox(expect0, 1e-12));
  EXPECT_EQ(out[1].values, f.q2.values());
  EXPECT_TRUE(out[2].values.isApprox(0.5 * f.q2.values() + 0.5 * f.q3.values(), 1e-12));
}

TEST(Merge, ExpertnessMeasuresOfTable21) {
  QTable q = Table({0, 0, 1, 1});
  Contribution c{1, &q, {}, 0};
  for (double r : {0.5, -0.25, 1.0}) c.stats.Add(r);
  EXPECT_DOUBLE_EQ(Expertness(config::Sharing::NORMAL, c, 1), 1.25);
  EXPECT_DOUBLE_EQ(Expertness(config::Sharing::ABSOLUTE, c, 1), 1.75);
  EXPECT_DOUBLE_EQ(Expertness(config::Sharing::POSITIVE, c, 1), 1.5);
  EXPECT_DOUBLE_EQ(Expertness(config::Sharing::NEGATIVE, c, 1), 0.25);
  // Rows with equal values: softmax certainty 1/2 each.
  EXPECT_DOUBLE_EQ(Expertness(config::Sharing::CERTAINTY, c, 1), 0.5);
  QTable sharp = Table({10, 0, 0, 10});
  c.table = &sharp;
  EXPECT_NEAR(Expertness(config::Sharing::CERTAINTY, c, 1), 1.0 / (1.0 + std::exp(-10.0)), 1e-12);
}

TEST(Merge, VisitWeightedAveragesByVisitsAndFallsBackToTheMean) {
  Fixture f;
  QTable::Visits n1 = QTable::Visits::Zero(2, 2);
  QTable::Visits n2 = QTable::Visits::Zero(2, 2);
  n1(0, 0) = 3;
  n2(0, 0) = 1;
  n2(1, 1) = 5;
  f.q1.SetVisits(n1);
  f.q2.SetVisits(n2);
  const auto out = MakeMergeStrategy("visit_weighted", Defaults())->Merge(f.in());
  EXPECT_DOUBLE_EQ(out[0].values(0, 0), (3 * 1.0 + 1 * 0.0) / 4);
  EXPECT_DOUBLE_EQ(out[0].values(1, 1), -4.0);               // only learner 2 visited
  EXPECT_DOUBLE_EQ(out[0].values(0, 1), (2.0 + 0 + 4) / 3);  // nobody visited: mean
}

// SameForAll is a promise the coordinator node relies on (it publishes one table for all):
// every strategy that makes it gives identical tables, sources and weights to every learner.
TEST(Merge, SameForAllStrategiesGiveEveryLearnerTheSameTable) {
  Fixture f;
  for (const auto& name : KnownStrategies()) {
    const auto strategy = MakeMergeStrategy(name, Defaults());
    const auto out = strategy->Merge(f.in());
    ASSERT_EQ(out.size(), 3u) << name;
    bool same = true;
    for (const auto& m : out) {
      same &= m.values == out.front().values && m.source_ids == out.front().source_ids &&
              m.weights == out.front().weights;
    }
    if (strategy->SameForAll()) {
      EXPECT_TRUE(same) << name;
    }
    EXPECT_EQ(strategy->SameForAll(),
              name == "equal" || name == "score_weighted" || name == "visit_weighted")
        << name;
  }
}

TEST(Merge, WrongShapeNamesTheAgent) {
  Fixture f;
  QTable odd(3, 2);
  auto in = f.in();
  in[2].table = &odd;
  try {
    MakeMergeStrategy("equal", Defaults())->Merge(in);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agent 3"), std::string::npos) << e.what();
  }
}

TEST(Merge, UnknownStrategyListsTheKnownOnes) {
  try {
    MakeMergeStrategy("best_guess", Defaults());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("best_guess"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("score_weighted"), std::string::npos);
  }
}

}  // namespace
}  // namespace brids::coordinator
