#include "simulator/kinematics/odometry.hpp"

namespace brids::sim {
namespace {

// Signed difference of two wrapping 16-bit counters, in (-32768, 32767].
int WrappedDelta(std::uint16_t now, std::uint16_t before) {
  const auto diff = static_cast<std::uint16_t>(now - before);
  return diff >= 0x8000u ? static_cast<int>(diff) - 0x10000 : static_cast<int>(diff);
}

}  // namespace

Odometry::Odometry(const DiffDriveParams& params, Pose2 start) : params_(params), pose_(start) {}

Pose2 Odometry::Update(std::uint16_t left_steps, std::uint16_t right_steps) {
  if (have_reference_) {
    const double per_step = params_.mm_per_step();
    const double left = WrappedDelta(left_steps, last_left_) * per_step;
    const double right = WrappedDelta(right_steps, last_right_) * per_step;
    pose_ = IntegrateWheelTravel(pose_, left, right, params_.axle_mm);
  }
  have_reference_ = true;
  last_left_ = left_steps;
  last_right_ = right_steps;
  return pose_;
}

void Odometry::Reset(Pose2 p) {
  pose_ = p;
  have_reference_ = false;
}

}  // namespace brids::sim
