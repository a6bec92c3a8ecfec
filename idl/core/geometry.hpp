// Geometry conventions shared by every BRIDS library and node.
//
// World frame: millimetres, x to the right along the arena's 2.2 m side, y up, origin at
// the arena's lower-left corner; angles in radians, counter-clockwise from +x.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace brids {

using Vec2 = Eigen::Vector2d;

inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

struct Pose2 {
  Vec2 position{0.0, 0.0};  // mm
  double theta = 0.0;       // rad, CCW from +x
};

// Wraps 'a' into [0, 2*pi).
inline double WrapTwoPi(double a) {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w -= kTwoPi;  // fmod of a tiny negative can round to 2*pi
  return w;
}

// Wraps 'a' into [-pi, pi).
inline double WrapPi(double a) { return WrapTwoPi(a + std::numbers::pi) - std::numbers::pi; }

// Bearing of 'to' seen from 'from', in [0, 2*pi). Zero vector gives 0.
inline double Bearing(const Vec2& from, const Vec2& to) {
  const Vec2 d = to - from;
  if (d.x() == 0.0 && d.y() == 0.0) return 0.0;
  return WrapTwoPi(std::atan2(d.y(), d.x()));
}

inline Vec2 UnitVector(double angle) { return {std::cos(angle), std::sin(angle)}; }

inline bool IsFinite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

}  // namespace brids
