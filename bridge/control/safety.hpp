// Safety logic of the bridge, driven with time passed in (nanoseconds of a monotonic clock),
// so tests are exact.
#pragma once

#include <cstdint>

namespace brids::bridge {

// Numbered as wire::RobotStopReason (the node checks it).
enum class StopReason {
  kNone,
  kNoCommand,          // never got a command, or the last one is older than the timeout
  kNoPose,             // never got a pose, or the last one is older than the timeout
  kEStop,              // the e-stop latch is engaged (dds::EStopWatch)
  kLinkDown,           // the robot's link is down
  kTrackingDisagrees,  // driven, its tracked pose does not follow its odometry (MotionAgreement)
  kOutsideFence,       // its pose is outside the geofence: it may only turn or move back in
};
const char* ToString(StopReason r);

// Stops a robot when the latest command or the latest pose is older than 'timeout_ns'.
// A value is fresh while now - received <= timeout.
class Watchdog {
 public:
  explicit Watchdog(std::int64_t timeout_ns) : timeout_ns_(timeout_ns) {}
  void CommandReceived(std::int64_t now_ns) { last_command_ns_ = now_ns; }
  void PoseReceived(std::int64_t now_ns) { last_pose_ns_ = now_ns; }
  [[nodiscard]] StopReason Check(std::int64_t now_ns) const;
  [[nodiscard]] std::int64_t timeout_ns() const { return timeout_ns_; }

 private:
  std::int64_t timeout_ns_;
  std::int64_t last_command_ns_ = -1;
  std::int64_t last_pose_ns_ = -1;
};

}  // namespace brids::bridge
