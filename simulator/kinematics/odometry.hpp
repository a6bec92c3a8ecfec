// Odometry from the e-puck's 16-bit wheel step counters (BTcom 'Q' reply).
#pragma once

#include <cstdint>

#include "idl/core/geometry.hpp"
#include "simulator/kinematics/diff_drive.hpp"

namespace brids::sim {

// Integrates raw, wrapping 16-bit step counters into a pose. Between two samples each wheel
// must have moved less than 32768 steps (at 1000 steps/s: sample at least every 32 s); the
// difference is taken modulo 2^16 as a signed value, so wrap-around in either direction is
// handled. The first sample after construction or Reset only sets the reference.
class Odometry {
 public:
  Odometry(const DiffDriveParams& params, Pose2 start);
  // Feeds one sample of the counters; returns the integrated pose.
  Pose2 Update(std::uint16_t left_steps, std::uint16_t right_steps);
  // Sets the pose to 'p'; the next sample sets the counter reference again.
  void Reset(Pose2 p);
  [[nodiscard]] const Pose2& pose() const { return pose_; }

 private:
  DiffDriveParams params_;
  Pose2 pose_;
  bool have_reference_ = false;
  std::uint16_t last_left_ = 0;
  std::uint16_t last_right_ = 0;
};

}  // namespace brids::sim
