// Tracked poses against ground truth (both as pose CSV rows): the figures of issue 5's
// acceptance criteria. Used by brids_track_offline --truth, the offline and node tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "perception/tracker/tracked_pose.hpp"

namespace brids::perception {

struct PoseScore {
  std::int64_t truth_rows = 0;     // ground-truth rows of the kind
  std::int64_t detected = 0;       // of them, with a MEASURED pose of the same id and kind
  double detected_fraction = 0.0;  // detected / truth_rows (0 without truth rows)
  double centre_rms_mm = 0.0;      // over the detected rows (infinity when none)
  double centre_max_mm = 0.0;
  double heading_rms_deg = 0.0;  // over detected rows from 'heading_from_frame' on
  std::int64_t wrong_id = 0;     // MEASURED poses of the kind whose id has no truth that frame
};

// Scores the 'tracked' poses of 'kind' against 'truth'. Heading errors count from frame
// 'heading_from_frame' (the beetle's head/tail needs motion to settle).
PoseScore ScorePoses(const std::vector<PoseRow>& truth, const std::vector<PoseRow>& tracked,
                     EntityKind kind, std::int64_t heading_from_frame = 0);

// Issue 5's acceptance targets: robots detected with the right id in >= 99.5 % of frames,
// centre <= 1 mm rms, heading <= 1 deg rms; beetle >= 99 %, <= 2 mm, heading (head/tail
// included, scored after the first second) <= 10 deg rms; no pose for an unknown id. "" when
// 'robots' and 'beetle' meet them all, else the missed ones ("robot centre 1.3 mm rms > 1").
std::string MissedTargets(const PoseScore& robots, const PoseScore& beetle);

// "detected 99.9 % (1498/1500), centre 0.17 mm rms (max 0.72), heading 0.17 deg rms, 0 wrong ids"
std::string Describe(const PoseScore& score);

}  // namespace brids::perception
