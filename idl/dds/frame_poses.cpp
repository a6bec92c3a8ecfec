#include "idl/dds/frame_poses.hpp"

#include <spdlog/fmt/fmt.h>

#include <set>

namespace brids::dds {

void CarryPose(wire::Frame& f, const wire::Pose& p) {
  f.pose_entity_ids.push_back(p.entity_id);
  f.pose_x_mm.push_back(p.x_mm);
  f.pose_y_mm.push_back(p.y_mm);
  f.pose_theta_rad.push_back(p.theta_rad);
  f.pose_quality.push_back(p.quality);
  f.pose_source = p.source;
  ++f.entity_count;
}

void CarryPoses(wire::Frame& f, const std::vector<wire::Pose>& poses) {
  f.entity_count = 0;
  f.pose_source = wire::PoseSource::kSim;
  for (auto* v : {&f.pose_x_mm, &f.pose_y_mm, &f.pose_theta_rad, &f.pose_quality}) v->clear();
  f.pose_entity_ids.clear();
  for (const wire::Pose& p : poses) CarryPose(f, p);
}

std::string FramePosesProblem(const wire::Frame& f) {
  const std::size_t n = f.pose_entity_ids.size();
  if (n == 0 && f.entity_count > 0) {
    return fmt::format(
        "it carries no poses but says entity_count {}: a writer of wire schema <= 8?",
        f.entity_count);
  }
  if (n != f.entity_count) {
    return fmt::format("it carries {} poses but says entity_count {}", n, f.entity_count);
  }
  for (const std::size_t m : {f.pose_x_mm.size(), f.pose_y_mm.size(), f.pose_theta_rad.size(),
                              f.pose_quality.size()}) {
    if (m != n) return fmt::format("its pose arrays differ in length ({} ids, {} values)", n, m);
  }
  std::set<std::int32_t> seen;
  for (const std::int32_t id : f.pose_entity_ids) {
    if (!seen.insert(id).second) return fmt::format("it carries entity {} twice", id);
  }
  return "";
}

wire::Pose CarriedPose(const wire::Frame& f, std::size_t i) {
  wire::Pose p;
  p.entity_id = f.pose_entity_ids[i];
  p.kind = p.entity_id == wire::kInsectEntityId ? wire::EntityKind::kInsect
                                                 : wire::EntityKind::kRobot;
  p.x_mm = f.pose_x_mm[i];
  p.y_mm = f.pose_y_mm[i];
  p.theta_rad = f.pose_theta_rad[i];
  p.episode = f.episode;
  p.frame = f.number;
  p.stamp_ns = f.stamp_ns;
  p.source = f.pose_source;
  p.quality = f.pose_quality[i];
  return p;
}

std::vector<wire::Pose> CarriedPoses(const wire::Frame& f) {
  std::vector<wire::Pose> out;
  out.reserve(f.pose_entity_ids.size());
  for (std::size_t i = 0; i < f.pose_entity_ids.size(); ++i) out.push_back(CarriedPose(f, i));
  return out;
}

}  // namespace brids::dds
