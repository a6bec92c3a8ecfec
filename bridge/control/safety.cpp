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
  }
  return "?";
}

StopReason Watchdog::Check(std::int64_t now_ns) const {
  if (last_command_ns_ < 0 || now_ns - last_command_ns_ > timeout_ns_)
    return StopReason::kNoCommand;
  if (last_pose_ns_ < 0 || now_ns - last_pose_ns_ > timeout_ns_) return StopReason::kNoPose;
  return StopReason::kNone;
}

void EStopLatch::Engage(std::int32_t source_id, const std::string& reason) {
  if (!engaged_) reason_ = "e-stop from source " + std::to_string(source_id) + ": " + reason;
  engaged_ = true;
}

bool EStopLatch::Clear() {
  const bool was = engaged_;
  engaged_ = false;
  reason_.clear();
  return was;
}

}  // namespace brids::bridge
