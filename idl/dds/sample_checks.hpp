// Checks every node applies to a sample from the bus before it uses it: the reason a sample is
// unusable, or "" when it is fine. The caller logs the reason with the sender and counts it.
#pragma once

#include <cstdint>
#include <string>

#include "idl/config/world.pb.h"
#include "idl/dds/messages.hpp"

namespace brids::dds {

// How far outside the arena a pose may lie and still be taken (tracker noise at a wall, a
// robot lifted off the edge); anything beyond is a broken tracker or a bad writer.
inline constexpr double kPoseOutsideArenaMm = 100;

// A pose of brids/pose or brids/truth: of a robot 1..robots (kind ROBOT) or the insect (kind
// INSECT), with a finite position and heading within the arena (plus kPoseOutsideArenaMm).
std::string PoseProblem(const wire::Pose& p, const config::World& world, std::uint32_t robots,
                        std::int32_t insect_id = wire::kInsectEntityId);

}  // namespace brids::dds
