// The poses a brids/frame sample carries (wire schema 9: Frame.pose_*, one primitive array per
// Pose member; idl/wire/brids.idl says why not sequence<Pose>). A frame's writer packs the
// poses it wrote on brids/pose for that frame; a learner unpacks them and decides on the one
// sample (idl/dds/README.md "Frames").
#pragma once

#include <string>
#include <vector>

#include "idl/dds/messages.hpp"

namespace brids::dds {

// Appends 'p' (of f's episode and number) to f's pose arrays and counts it in entity_count;
// pose_source becomes p's.
void CarryPose(wire::Frame& f, const wire::Pose& p);
// Sets f's pose arrays, pose_source and entity_count from 'poses' alone (pose_source kSim when
// there are none).
void CarryPoses(wire::Frame& f, const std::vector<wire::Pose>& poses);

// Why f's pose arrays cannot be unpacked ("" when they can): their lengths differ from each
// other or from entity_count, or an entity id comes twice. A frame that says it has entities
// but carries none is a writer of schema <= 8, and nothing to act on. (A tracker's frame with
// every entity lost carries 0 of 0, and is a frame.) The poses' own content is PoseProblem's
// (sample_checks.hpp).
std::string FramePosesProblem(const wire::Frame& f);

// Pose i of those f carries (i < f.pose_entity_ids.size()), as its writer wrote it: of f's
// episode, number and stamp_ns, kind INSECT for kInsectEntityId and ROBOT otherwise, source
// f.pose_source. Requires FramePosesProblem(f) to be "".
wire::Pose CarriedPose(const wire::Frame& f, std::size_t i);
// All of them, in order.
std::vector<wire::Pose> CarriedPoses(const wire::Frame& f);

}  // namespace brids::dds
