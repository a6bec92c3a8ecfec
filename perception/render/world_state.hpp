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

struct WorldState {
  std::vector<RobotState> robots;
  // The beetle's silhouette centroid and head direction; empty when there is none.
  std::optional<Pose2> beetle;
};

}  // namespace brids::perception
