// What the tracker reports per entity and frame, and the pose CSV both the offline tracker
// and the renderer's ground truth use:
//   frame,entity_id,kind,x_mm,y_mm,theta_rad,quality,state
// kind is ROBOT or INSECT; state is MEASURED, PREDICTED (bridged by the motion filter),
// LOST (x, y, theta are nan, quality 0) or TRUTH (ground truth files).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl/core/geometry.hpp"

namespace brids::perception {

enum class EntityKind { kRobot, kInsect };
enum class TrackState { kMeasured, kPredicted, kLost, kTruth };

struct TrackedPose {
  std::uint32_t entity_id = 0;
  EntityKind kind = EntityKind::kRobot;
  Pose2 pose;            // mm, rad in [0, 2pi); nan when LOST
  double quality = 0.0;  // 0..1: 1 = clean measurement, decays while predicted, 0 when lost
  TrackState state = TrackState::kLost;
};

struct PoseRow {
  std::int64_t frame = 0;
  TrackedPose pose;
};

const char* ToString(EntityKind kind);
const char* ToString(TrackState state);

void WritePoseCsvHeader(std::ostream& out);
void WritePoseRows(std::ostream& out, std::int64_t frame, const std::vector<TrackedPose>& poses);

// Reads a pose CSV; throws std::runtime_error naming file:line for a malformed row.
std::vector<PoseRow> ReadPoseCsv(const std::filesystem::path& file);

}  // namespace brids::perception
