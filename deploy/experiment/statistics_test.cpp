#include "deploy/experiment/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace brids::deploy {
namespace {

TEST(Statistics, StudentTQuantilesMatchTables) {
  // Standard two-sided 95 % critical values.
  EXPECT_NEAR(StudentTQuantile(0.95, 1), 12.706, 1e-3);
  EXPECT_NEAR(StudentTQuantile(0.95, 4), 2.776, 1e-3);
  EXPECT_NEAR(StudentTQuantile(0.95, 29), 2.045, 1e-3);
  EXPECT_NEAR(StudentTQuantile(0.95, 99), 1.984, 1e-3);
  EXPECT_NEAR(StudentTQuantile(0.99, 10), 3.169, 1e-3);
  EXPECT_NEAR(StudentTQuantile(0.95, 1e7), 1.960, 1e-3);
}

TEST(Statistics, MeanIntervalOfAKnownSample) {
  // x = 1..5: mean 3, sd sqrt(2.5), half width 2.776 * sqrt(2.5) / sqrt(5).
  const std::vector<double> x{1, 2, 3, 4, 5};
  const Interval i = MeanInterval(x);
  EXPECT_DOUBLE_EQ(i.mean, 3.0);
  EXPECT_NEAR(i.sd, std::sqrt(2.5), 1e-12);
  EXPECT_NEAR(i.half_width, 2.7764451 * std::sqrt(2.5) / std::sqrt(5.0), 1e-6);
  EXPECT_EQ(MeanInterval(std::vector<double>{7}).half_width, 0.0);
}

TEST(Statistics, PairedDifferenceRemovesTheSharedPart) {
  const std::vector<double> a{10, 20, 30, 40};
  const std::vector<double> b{9, 19, 29, 39.0};
  const Interval d = PairedDifference(a, b);
  EXPECT_DOUBLE_EQ(d.mean, 1.0);
  EXPECT_NEAR(d.half_width, 0.0, 1e-12);
  EXPECT_THROW(PairedDifference(a, std::vector<double>{1}), std::invalid_argument);
}

TEST(Statistics, WilcoxonOnAKnownCase) {
  // Differences 1, 2, 3, -4, 5, 6, 7, 8 (no ties): W+ = 32, W- = 4, n = 8.
  const std::vector<double> a{1, 2, 3, 0, 5, 6, 7, 8};
  const std::vector<double> b{0, 0, 0, 4, 0, 0, 0, 0};
  const WilcoxonResult w = WilcoxonSignedRank(a, b);
  EXPECT_EQ(w.n, 8u);
  EXPECT_DOUBLE_EQ(w.w_plus, 32.0);
  EXPECT_DOUBLE_EQ(w.w_minus, 4.0);
  // mean 18, var 8*9*17/24 = 51: z = (32 - 18 - 0.5) / sqrt(51)
  EXPECT_NEAR(w.z, 13.5 / std::sqrt(51.0), 1e-12);
  EXPECT_NEAR(w.p_two_sided, 0.0587, 1e-3);
}

TEST(Statistics, WilcoxonDropsZerosAndAveragesTies) {
  const std::vector<double> a{1, 1, 2, 5};
  const std::vector<double> b{0, 0, 2, 6};  // differences 1, 1, 0, -1
  const WilcoxonResult w = WilcoxonSignedRank(a, b);
  EXPECT_EQ(w.n, 3u);
  EXPECT_DOUBLE_EQ(w.w_plus, 4.0);  // ranks 2, 2
  EXPECT_DOUBLE_EQ(w.w_minus, 2.0);
}

}  // namespace
}  // namespace brids::deploy
