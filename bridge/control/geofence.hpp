// The geofence: where a robot's centre may be driven. world.arena inset by the robot's body
// radius and bridge.geofence_margin_mm, so a robot driven to any point inside it stays clear
// of the walls and in the camera's view. Pure geometry, no time.
#pragma once

#include <string>

#include "idl/config/world.pb.h"
#include "idl/core/geometry.hpp"

namespace brids::bridge {

class Geofence {
 public:
  // The rectangle [min, max] (min <= max in both axes).
  Geofence(const Vec2& min, const Vec2& max) : min_(min), max_(max) {}
  // world.arena (origin at its lower-left corner) inset by world.robot.body_radius_mm + margin;
  // throws config::ConfigError naming both when the inset leaves no room.
  static Geofence FromConfig(const config::World& world, double margin_mm);
  [[nodiscard]] bool Contains(const Vec2& p) const;
  // The nearest point of the fence (itself inside); non-finite input is returned unchanged.
  [[nodiscard]] Vec2 Clamp(const Vec2& p) const;
  // From outside, the way back in: Clamp(p) - p (zero inside).
  [[nodiscard]] Vec2 Inward(const Vec2& p) const { return Clamp(p) - p; }
  // The fence moved in by 'mm' on every side (to its centre line when narrower): targets are
  // clamped into the fence inset by the control tolerance, so a robot that stops within the
  // tolerance of its target stops inside the fence.
  [[nodiscard]] Geofence Inset(double mm) const;
  // "x 85..2115, y 85..1715 mm"
  [[nodiscard]] std::string Describe() const;

 private:
  Vec2 min_, max_;
};

}  // namespace brids::bridge
