#include "idl/core/geometry.hpp"

#include <gtest/gtest.h>

namespace brids {
namespace {

TEST(Geometry, WrapTwoPiStaysInRange) {
  for (double a : {-7.0 * kTwoPi, -1e-17, 0.0, 1.0, kTwoPi, kTwoPi - 1e-15, 13.0}) {
    const double w = WrapTwoPi(a);
    EXPECT_GE(w, 0.0) << a;
    EXPECT_LT(w, kTwoPi) << a;
  }
  EXPECT_NEAR(WrapTwoPi(-std::numbers::pi / 2), 1.5 * std::numbers::pi, 1e-12);
}

TEST(Geometry, WrapPiIsSymmetricHalfOpen) {
  EXPECT_NEAR(WrapPi(3 * std::numbers::pi / 2), -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(WrapPi(std::numbers::pi), -std::numbers::pi, 1e-12);
}

TEST(Geometry, BearingIsCounterClockwiseFromX) {
  EXPECT_NEAR(Bearing({0, 0}, {1, 0}), 0.0, 1e-12);
  EXPECT_NEAR(Bearing({0, 0}, {0, 1}), std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(Bearing({0, 0}, {0, -1}), 1.5 * std::numbers::pi, 1e-12);
  EXPECT_EQ(Bearing({3, 3}, {3, 3}), 0.0);
}

}  // namespace
}  // namespace brids
