#include "agents/node/learning_wire.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace brids::agents {
namespace {

QTable Sample() {
  QTable t(4, 3);
  QTable::Values v(4, 3);
  QTable::Visits n(4, 3);
  for (int i = 0; i < 12; ++i) {
    v(i / 3, i % 3) = 0.1 * i - 0.3;
    n(i / 3, i % 3) = static_cast<std::uint32_t>(i * 7);
  }
  t.SetValues(v);
  t.SetVisits(n);
  return t;
}

TEST(LearningWire, QTableRoundTripsExactly) {
  const QTable t = Sample();
  const wire::QTable m = ToWire(2, 5, t);
  EXPECT_EQ(m.n_states, 4u);
  EXPECT_EQ(m.values.size(), 12u);
  EXPECT_EQ(m.values[1 * 3 + 2], t.at(1, 2));  // row-major
  const QTable back = FromWire(m, 4, 3);
  EXPECT_EQ(back.values(), t.values());
  EXPECT_EQ(back.visit_counts(), t.visit_counts());
}

TEST(LearningWire, WrongShapeOrNonFiniteTablesAreRejectedNamingTheAgent) {
  wire::QTable m = ToWire(7, 1, Sample());
  EXPECT_THROW((void)FromWire(m, 640, 8), std::invalid_argument);
  m.values.pop_back();
  try {
    (void)FromWire(m, 4, 3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agent 7"), std::string::npos) << e.what();
  }
  m = ToWire(7, 1, Sample());
  m.values[4] = std::nan("");
  EXPECT_THROW((void)FromWire(m, 4, 3), std::invalid_argument);
  m = ToWire(7, 1, Sample());
  m.visits.resize(3);
  EXPECT_THROW((void)FromWire(m, 4, 3), std::invalid_argument);
}

TEST(LearningWire, MergedValuesAreChecked) {
  wire::MergedQTable m;
  m.target_agent_id = 3;
  m.n_states = 4;
  m.n_actions = 3;
  m.values.assign(12, 0.5);
  EXPECT_EQ(MergedValues(m, 4, 3)(3, 2), 0.5);
  m.values[0] = INFINITY;
  EXPECT_THROW((void)MergedValues(m, 4, 3), std::invalid_argument);
}

TEST(LearningWire, StatsRoundTripExactly) {
  EpisodeStats s;
  for (double r : {0.3, -0.7, 0.0, 0.1111111111111, -0.2}) s.Add(r);
  const EpisodeStats back = FromWire(ToWire(1, 1, s));
  EXPECT_EQ(back.iterations, s.iterations);
  EXPECT_EQ(back.sum_reward, s.sum_reward);
  EXPECT_EQ(back.sum_abs_reward, s.sum_abs_reward);
  EXPECT_EQ(back.sum_positive, s.sum_positive);
  EXPECT_EQ(back.sum_negative, s.sum_negative);
  EXPECT_EQ(back.nonnegative, s.nonnegative);
  EXPECT_EQ(back.average_reward(), s.average_reward());
  wire::EpisodeStats bad = ToWire(1, 1, s);
  bad.reward_sum = NAN;
  EXPECT_THROW((void)FromWire(bad), std::invalid_argument);
}

}  // namespace
}  // namespace brids::agents
