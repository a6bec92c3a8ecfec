// Between the perception libraries and the wire: tracked poses as brids/pose samples, and the
// renderer's world state from the simulator's brids/truth poses (perception in the loop).
// Plain functions, no DDS entities; used by the tracker and viewer nodes.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "idl/config/perception.pb.h"
#include "idl/dds/messages.hpp"
#include "perception/render/world_state.hpp"
#include "perception/tracker/tracked_pose.hpp"

namespace brids::perception {

// The brids/pose sample of 'pose' (source TRACKER) for frame 'frame' of 'episode'. A LOST pose
// has no position: callers must not publish it (nullopt).
std::optional<wire::Pose> ToWirePose(const TrackedPose& pose, std::uint32_t episode,
                                     std::uint32_t frame, std::int64_t stamp_ns);

// robot id -> ArUco marker id from perception.markers (empty: marker i is robot i for
// 1..default_robot_count).
std::map<std::uint32_t, std::uint32_t> RobotMarkers(const config::Perception& perception);

// The state to render for frame 'frame' of 'episode' from the latest truth pose per entity:
// robots 1..'robots' (each carrying its marker) and the insect ('insect_id'). nullopt while
// one of them has not arrived for that frame yet. Throws std::invalid_argument naming the robot
// when a robot has no marker.
std::optional<WorldState> SceneFromTruth(const std::map<std::int32_t, wire::Pose>& truth,
                                         std::uint32_t episode, std::uint32_t frame,
                                         std::uint32_t robots, std::int32_t insect_id,
                                         const std::map<std::uint32_t, std::uint32_t>& markers);

}  // namespace brids::perception
