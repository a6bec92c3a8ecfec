#include "idl/core/random_stream.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace brids {
namespace {

TEST(RandomStream, SameKeyGivesSameSequence) {
  RandomStream a(42, "insect", 0);
  RandomStream b(42, "insect", 0);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.NextU64(), b.NextU64());
}

TEST(RandomStream, AnyDifferingKeyPartGivesAnotherSequence) {
  RandomStream base(42, "explore", 1);
  RandomStream seed(43, "explore", 1);
  RandomStream name(42, "insect", 1);
  RandomStream id(42, "explore", 2);
  const auto first = base.NextU64();
  EXPECT_NE(first, seed.NextU64());
  EXPECT_NE(first, name.NextU64());
  EXPECT_NE(first, id.NextU64());
}

TEST(RandomStream, UniformMomentsAndRange) {
  RandomStream r(7, "u");
  double sum = 0.0;
  double sq = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sq += u * u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sq / n - (sum / n) * (sum / n), 1.0 / 12.0, 0.002);
}

TEST(RandomStream, IndexIsUnbiased) {
  RandomStream r(7, "i");
  std::vector<int> counts(9, 0);
  const int n = 90000;
  for (int i = 0; i < n; ++i) ++counts[r.Index(9)];
  for (int c : counts) EXPECT_NEAR(c, n / 9, 5 * std::sqrt(n / 9.0));
}

TEST(RandomStream, NormalMoments) {
  RandomStream r(7, "n");
  double sum = 0.0;
  double sq = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal(2.0, 3.0);
    sum += x;
    sq += x * x;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 2.0, 0.03);
  EXPECT_NEAR(std::sqrt(sq / n - mean * mean), 3.0, 0.03);
}

TEST(RandomStream, SaveRestoreContinuesTheSequence) {
  RandomStream r(9, "ckpt", 3);
  for (int i = 0; i < 11; ++i) r.Normal();
  const auto state = r.Save();
  std::vector<double> expected;
  for (int i = 0; i < 20; ++i) expected.push_back(r.Normal());
  RandomStream other(1, "other");
  other.Restore(state);
  for (double e : expected) EXPECT_EQ(other.Normal(), e);
}

}  // namespace
}  // namespace brids
