// The plain ground-truth world state the renderer draws: what the simulator knows, without
// any DDS or simulator types, so the live viewer and the simulator's perception-in-the-loop
// mode can hand their own states over.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "idl/core/geometry.hpp"

namespace brids::perception {

struct RobotState {
  std::uint32_t marker_id = 0;  // the ArUco id on top of the robot
  Pose2 pose;                   // centre and heading of the robot (mm, rad)
};

// A flat marker lying at a fixed place (a calibration reference glued to the floor, z = 0, or
// on a post): the black square of 'side_mm', the marker's top edge towards +y rotated by
// 'theta' about z, on a white square one and a half times as wide.
struct ReferenceMarkerState {
  std::uint32_t marker_id = 0;
  Vec2 centre{0, 0};
  double height_mm = 0.0;
  double side_mm = 70.0;
  double theta = 0.0;
};

struct WorldState {
  std::vector<RobotState> robots;
  std::vector<ReferenceMarkerState> reference_markers;
  // The beetle's silhouette centroid and head direction; empty when there is none.
  std::optional<Pose2> beetle;
};

}  // namespace brids::perception
