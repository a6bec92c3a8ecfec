#include "idl/dds/sample_checks.hpp"

#include <spdlog/fmt/fmt.h>

#include <cmath>

namespace brids::dds {

std::string PoseProblem(const wire::Pose& p, const config::World& world, std::uint32_t robots,
                        std::int32_t insect_id) {
  const bool robot = p.entity_id >= 1 && p.entity_id <= static_cast<std::int64_t>(robots);
  if (!robot && p.entity_id != insect_id) {
    return fmt::format("entity id not in this deployment (robots 1..{}, the insect {})", robots,
                       insect_id);
  }
  if (p.kind != wire::EntityKind::kRobot && p.kind != wire::EntityKind::kInsect) {
    return fmt::format("unknown entity kind {}", static_cast<std::uint32_t>(p.kind));
  }
  // The id says what it is: a zero-initialised pose (entity 0, kind ROBOT) is not the beetle.
  if (robot != (p.kind == wire::EntityKind::kRobot)) {
    return fmt::format("entity {} is {} but its kind is {}", p.entity_id,
                       robot ? "a robot" : "the insect", robot ? "INSECT" : "ROBOT");
  }
  if (!std::isfinite(p.x_mm) || !std::isfinite(p.y_mm)) return "non-finite position";
  if (!std::isfinite(p.theta_rad)) return "non-finite heading";
  const double m = kPoseOutsideArenaMm;
  const double w = world.arena().width_mm();
  const double h = world.arena().height_mm();
  if (p.x_mm < -m || p.x_mm > w + m || p.y_mm < -m || p.y_mm > h + m) {
    return fmt::format("({:.0f}, {:.0f}) mm is outside the {:.0f} x {:.0f} mm arena", p.x_mm,
                       p.y_mm, w, h);
  }
  return "";
}

}  // namespace brids::dds
