#include "bridge/control/geofence.hpp"

#include <algorithm>
#include <cstdio>

#include "idl/config/config_loader.hpp"

namespace brids::bridge {

Geofence Geofence::FromConfig(const config::World& world, double margin_mm) {
  const double inset = world.robot().body_radius_mm() + margin_mm;
  const Vec2 min(inset, inset);
  const Vec2 max(world.arena().width_mm() - inset, world.arena().height_mm() - inset);
  if (max.x() < min.x() || max.y() < min.y()) {
    char why[200];
    std::snprintf(why, sizeof why,
                  "bridge.geofence_margin_mm %g + world.robot.body_radius_mm %g leaves no room in "
                  "the %g x %g mm world.arena",
                  margin_mm, world.robot().body_radius_mm(), world.arena().width_mm(),
                  world.arena().height_mm());
    throw config::ConfigError(why);
  }
  return {min, max};
}

bool Geofence::Contains(const Vec2& p) const {
  return p.x() >= min_.x() && p.x() <= max_.x() && p.y() >= min_.y() && p.y() <= max_.y();
}

Vec2 Geofence::Clamp(const Vec2& p) const {
  if (!IsFinite(p)) return p;
  return {std::clamp(p.x(), min_.x(), max_.x()), std::clamp(p.y(), min_.y(), max_.y())};
}

Geofence Geofence::Inset(double mm) const {
  const Vec2 centre = 0.5 * (min_ + max_);
  const Vec2 lo = (min_.array() + mm).min(centre.array()).matrix();
  const Vec2 hi = (max_.array() - mm).max(centre.array()).matrix();
  return {lo, hi};
}

std::string Geofence::Describe() const {
  char text[120];
  std::snprintf(text, sizeof text, "x %.0f..%.0f, y %.0f..%.0f mm", min_.x(), max_.x(), min_.y(),
                max_.y());
  return text;
}

}  // namespace brids::bridge
