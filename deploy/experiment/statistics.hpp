// Small-sample statistics for reporting experiments: means with Student-t 95 % confidence
// intervals, paired differences over the same seeds, and the Wilcoxon signed-rank test.
#pragma once

#include <span>
#include <vector>

namespace brids::deploy {

struct Interval {
  double mean = 0.0;
  double sd = 0.0;          // sample standard deviation (n - 1)
  double half_width = 0.0;  // of the two-sided confidence interval
  std::size_t n = 0;
  [[nodiscard]] double lo() const { return mean - half_width; }
  [[nodiscard]] double hi() const { return mean + half_width; }
};

// Two-sided Student-t quantile: P(|T| <= q) = 'confidence' with 'df' degrees of freedom.
double StudentTQuantile(double confidence, double df);

// Mean and two-sided confidence interval (default 95 %). n < 2 gives a zero half width.
Interval MeanInterval(std::span<const double> x, double confidence = 0.95);

// The interval of the paired differences a[i] - b[i] (same seeds). Sizes must match
// (std::invalid_argument otherwise).
Interval PairedDifference(std::span<const double> a, std::span<const double> b,
                          double confidence = 0.95);

struct WilcoxonResult {
  double w_plus = 0.0;   // sum of ranks of positive differences
  double w_minus = 0.0;  // sum of ranks of negative differences
  std::size_t n = 0;     // non-zero differences
  double z = 0.0;        // normal approximation with tie correction
  double p_two_sided = 1.0;
};

// Wilcoxon signed-rank test of the paired differences a[i] - b[i] (zeros dropped, average
// ranks for ties, normal approximation).
WilcoxonResult WilcoxonSignedRank(std::span<const double> a, std::span<const double> b);

}  // namespace brids::deploy
