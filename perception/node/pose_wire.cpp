#include "perception/node/pose_wire.hpp"

#include <cmath>
#include <stdexcept>

namespace brids::perception {

std::optional<wire::Pose> ToWirePose(const TrackedPose& pose, std::uint32_t episode,
                                     std::uint32_t frame, std::int64_t stamp_ns) {
  if (pose.state == TrackState::kLost || !IsFinite(pose.pose.position) ||
      !std::isfinite(pose.pose.theta)) {
    return std::nullopt;
  }
  wire::Pose p;
  p.entity_id = static_cast<std::int32_t>(pose.entity_id);
  p.kind = pose.kind == EntityKind::kInsect ? wire::EntityKind::kInsect : wire::EntityKind::kRobot;
  p.x_mm = pose.pose.position.x();
  p.y_mm = pose.pose.position.y();
  p.theta_rad = pose.pose.theta;
  p.episode = episode;
  p.frame = frame;
  p.stamp_ns = stamp_ns;
  p.source = wire::PoseSource::kTracker;
  p.quality = pose.quality;
  return p;
}

std::map<std::uint32_t, std::uint32_t> RobotMarkers(const config::Perception& perception) {
  std::map<std::uint32_t, std::uint32_t> out;
  if (perception.markers_size() == 0) {
    for (std::uint32_t i = 1; i <= perception.default_robot_count(); ++i) out[i] = i;
  }
  for (const auto& m : perception.markers()) out[m.robot_id()] = m.marker_id();
  return out;
}

std::optional<WorldState> SceneFromTruth(const std::map<std::int32_t, wire::Pose>& truth,
                                         std::uint32_t episode, std::uint32_t frame,
                                         std::uint32_t robots, std::int32_t insect_id,
                                         const std::map<std::uint32_t, std::uint32_t>& markers) {
  auto at = [&](std::int32_t id) -> const wire::Pose* {
    const auto it = truth.find(id);
    if (it == truth.end() || it->second.episode != episode || it->second.frame != frame) {
      return nullptr;
    }
    return &it->second;
  };
  WorldState state;
  for (std::uint32_t r = 1; r <= robots; ++r) {
    const wire::Pose* p = at(static_cast<std::int32_t>(r));
    if (p == nullptr) return std::nullopt;
    const auto m = markers.find(r);
    if (m == markers.end()) {
      throw std::invalid_argument("perception.markers: robot " + std::to_string(r) +
                                  " has no marker (add a marker for it or raise "
                                  "perception.default_robot_count)");
    }
    state.robots.push_back({m->second, Pose2{Vec2(p->x_mm, p->y_mm), p->theta_rad}});
  }
  const wire::Pose* insect = at(insect_id);
  if (insect == nullptr) return std::nullopt;
  state.beetle = Pose2{Vec2(insect->x_mm, insect->y_mm), insect->theta_rad};
  return state;
}

}  // namespace brids::perception
