// MergeWithPartials (sharing.partial_sums) against the per-table merge: hand-worked tables,
// then seeded random ones within the documented bound (N + 2) * DBL_EPSILON * max_i |Q_i(s,a)|.
#include <gtest/gtest.h>

#include <cfloat>
#include <random>

#include "coordinator/merge.hpp"

namespace brids::coordinator {
namespace {

using agents::PartialKind;
using agents::QTable;
using Values = QTable::Values;

QTable Table(std::initializer_list<double> v, std::initializer_list<std::uint32_t> n = {}) {
  QTable t(2, 2);
  Values m(2, 2);
  QTable::Visits visits = QTable::Visits::Zero(2, 2);
  auto it = v.begin();
  auto nt = n.begin();
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      m(r, c) = *it++;
      if (nt != n.end()) visits(r, c) = *nt++;
    }
  }
  t.SetValues(m);
  t.SetVisits(visits);
  return t;
}

TEST(PartialMerge, EqualOfTwoHostsIsTheMeanOfAllTables) {
  const QTable q1 = Table({1, 2, 3, 4}), q2 = Table({0, 0, 6, -4}), q3 = Table({2, 4, 0, 3});
  // Host A hosts 1 and 2 (one partial), learner 3 sends its own table.
  const auto a = agents::SumOf(PartialKind::kEqual, 4, {{2, &q2}, {1, &q1}});
  EXPECT_EQ(a.source_ids, (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(a.values, (Values(2, 2) << 1, 2, 9, 0).finished());
  const MergedTable m = MergeWithPartials("equal", {{3, &q3, {}, 0.0}}, {a});
  // (1+0+2)/3, (2+0+4)/3, (3+6+0)/3, (4-4+3)/3: exact in either order here.
  EXPECT_EQ(m.values, (Values(2, 2) << 1.0, 2.0, 3.0, 1.0).finished());
  EXPECT_EQ(m.source_ids, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(m.weights, std::vector<double>(3, 1.0 / 3.0));
  EXPECT_EQ(m.target_agent_id, 0u);
}

TEST(PartialMerge, VisitWeightedWeighsByVisitsAndTakesTheMeanWhereNobodyWent) {
  // Cell (1,1) visited by nobody: the mean (4 + -4 + 3) / 3.
  const QTable q1 = Table({1, 2, 3, 4}, {1, 0, 2, 0});
  const QTable q2 = Table({0, 0, 6, -4}, {3, 0, 2, 0});
  const QTable q3 = Table({2, 4, 0, 3}, {0, 4, 0, 0});
  const auto a = agents::SumOf(PartialKind::kVisitWeighted, 1, {{1, &q1}, {2, &q2}});
  EXPECT_EQ(a.source_visits, (std::vector<double>{3, 5}));
  EXPECT_EQ(a.visits, (Values(2, 2) << 4, 0, 4, 0).finished());
  EXPECT_EQ(a.visit_values, (Values(2, 2) << 1, 0, 18, 0).finished());
  const auto b = agents::SumOf(PartialKind::kVisitWeighted, 1, {{3, &q3}});
  const MergedTable m = MergeWithPartials("visit_weighted", {}, {b, a});
  // (1*1 + 3*0) / 4; 4*4 / 4; (2*3 + 2*6) / 4; mean (4 - 4 + 3) / 3
  EXPECT_EQ(m.values, (Values(2, 2) << 0.25, 4.0, 4.5, 1.0).finished());
  EXPECT_EQ(m.source_ids, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(m.weights, (std::vector<double>{3.0 / 12, 5.0 / 12, 4.0 / 12}));
}

TEST(PartialMerge, RefusesASourceTwiceAndStrategiesWithoutPartialSums) {
  const QTable q1 = Table({1, 2, 3, 4}), q2 = Table({0, 0, 6, -4});
  const auto a = agents::SumOf(PartialKind::kEqual, 1, {{1, &q1}, {2, &q2}});
  EXPECT_THROW(MergeWithPartials("equal", {{2, &q2, {}, 0.0}}, {a}), std::invalid_argument);
  EXPECT_THROW(MergeWithPartials("score_weighted", {}, {a}), std::invalid_argument);
  EXPECT_THROW(MergeWithPartials("equal", {}, {}), std::invalid_argument);
  EXPECT_THROW(agents::SumOf(PartialKind::kEqual, 1, {{1, &q1}, {1, &q1}}), std::invalid_argument);
  const QTable big(3, 2);
  EXPECT_THROW(agents::SumOf(PartialKind::kEqual, 1, {{1, &q1}, {2, &big}}), std::invalid_argument);
}

// Seeded random tables of the deployment's shape (640 x 9) with values over several orders of
// magnitude and sparse visits, split over hosts of several learners each as the bench runs them,
// against the per-table merge of the same tables: per cell within (N + 2) eps max |Q|; weights
// and source ids identical.
TEST(PartialMerge, SeededRandomTablesAgreeWithThePerTableMergeWithinTheBound) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-3, 4);
  std::uniform_int_distribution<std::uint32_t> visits(0, 40);
  std::bernoulli_distribution visited(0.3);
  for (const std::uint32_t n : {3u, 10u, 30u, 100u}) {
    for (const std::uint32_t per_host : {1u, 3u, 25u}) {
      std::vector<QTable> tables;
      for (std::uint32_t i = 0; i < n; ++i) {
        QTable t(640, 9);
        Values v(640, 9);
        QTable::Visits c(640, 9);
        for (Eigen::Index k = 0; k < v.size(); ++k) {
          v.data()[k] = unit(rng) * std::pow(10.0, exponent(rng));
          c.data()[k] = visited(rng) ? visits(rng) : 0;
        }
        t.SetValues(v);
        t.SetVisits(c);
        tables.push_back(std::move(t));
      }
      std::vector<Contribution> all;
      for (std::uint32_t i = 0; i < n; ++i) all.push_back({i + 1, &tables[i], {}, 0.0});
      for (const std::string strategy : {"equal", "visit_weighted"}) {
        const auto kind = *agents::PartialKindOf(strategy);
        std::vector<agents::PartialSum> partials;
        std::vector<Contribution> flat;
        for (std::uint32_t first = 0; first < n; first += per_host) {
          if (per_host == 1) {
            flat.push_back(all[first]);
            continue;
          }
          std::vector<std::pair<std::uint32_t, const QTable*>> host;
          for (std::uint32_t i = first; i < std::min(n, first + per_host); ++i) {
            host.emplace_back(i + 1, &tables[i]);
          }
          partials.push_back(agents::SumOf(kind, 1, host));
        }
        const MergedTable got = MergeWithPartials(strategy, flat, partials);
        const MergedTable want = MakeMergeStrategy(strategy, config::Sharing{})->Merge(all).front();
        EXPECT_EQ(got.source_ids, want.source_ids);
        EXPECT_EQ(got.weights, want.weights) << strategy << " n " << n;
        double worst = 0.0;  // the largest |difference| / bound seen
        for (Eigen::Index k = 0; k < got.values.size(); ++k) {
          double max_q = 0.0;
          for (const QTable& t : tables) max_q = std::max(max_q, std::abs(t.values().data()[k]));
          const double bound = (n + 2) * DBL_EPSILON * max_q;
          const double d = std::abs(got.values.data()[k] - want.values.data()[k]);
          ASSERT_LE(d, bound) << strategy << " n " << n << " per host " << per_host << " cell " << k
                              << ": " << got.values.data()[k] << " vs " << want.values.data()[k];
          if (bound > 0) worst = std::max(worst, d / bound);
        }
        RecordProperty(strategy + "_n" + std::to_string(n) + "_per" + std::to_string(per_host),
                       std::to_string(worst));
      }
    }
  }
}

}  // namespace
}  // namespace brids::coordinator
