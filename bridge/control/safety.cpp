#include "bridge/control/safety.hpp"

namespace brids::bridge {

const char* ToString(StopReason r) {
  switch (r) {
    case StopReason::kNone:
      return "none";
    case StopReason::kNoCommand:
      return "no fresh command";
    case StopReason::kNoPose:
      return "no fresh pose";
    case StopReason::kEStop:
      return "e-stop";
    case StopReason::kLinkDown:
      return "link down";
    case StopReason::kTrackingDisagrees:
      return "tracked pose does not follow odometry";
    case StopReason::kOutsideFence:
      return "outside the geofence: only moves back in";
  }
  return "?";
}

StopReason Watchdog::Check(std::int64_t now_ns) const {
  if (last_command_ns_ < 0 || now_ns - last_command_ns_ > timeout_ns_)
    return StopReason::kNoCommand;
  if (last_pose_ns_ < 0 || now_ns - last_pose_ns_ > timeout_ns_) return StopReason::kNoPose;
  return StopReason::kNone;
}

}  // namespace brids::bridge
