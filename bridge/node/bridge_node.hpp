// brids_bridge: the real-robot backend as a DDS node (a thin adapter). It reads brids/action
// (targets), brids/pose (tracked robots and beetle), brids/estop and brids/operator; turns
// each robot's action into wheel commands (bridge/control) and hands them to the robot's link
// worker (bridge/link, one thread per robot); publishes brids/telemetry.
//
// Safety: a robot's motors stop when its watchdog fires (no fresh action or no fresh pose
// within bridge.timeouts.watchdog_s), while the e-stop latch is engaged (cleared only by an
// operator CLEAR_ESTOP), while its tracked pose does not follow its wheel odometry
// (MotionAgreement, bridge.tracking; cleared when they agree again or by CLEAR_ESTOP), and on
// shutdown (SIGINT/SIGTERM: every worker sends its stop bytes). Targets beyond the geofence are
// clamped onto it; outside it a robot only turns or moves back in.
#pragma once

#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "bridge/control/motion.hpp"
#include "bridge/control/safety.hpp"
#include "bridge/control/tracking.hpp"
#include "bridge/link/robot_worker.hpp"
#include "idl/dds/estop.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/sample_checks.hpp"

namespace brids::bridge {

class BridgeNode {
 public:
  static constexpr std::string_view kKind = "bridge";
  explicit BridgeNode(dds::NodeContext& ctx);
  int Run();

 private:
  struct Robot {
    std::unique_ptr<RobotWorker> worker;
    Watchdog watchdog;
    PoseTracker tracker;
    std::optional<Vec2> target;
    board::State actuators;
    MotionAgreement agreement;
    StopReason stopped = StopReason::kNoCommand;
    std::string stop_detail = ToString(StopReason::kNoCommand);
    std::uint64_t last_cycles = 0;
    std::uint64_t targets_clamped = 0;
    std::chrono::steady_clock::time_point clamp_logged{};  // rate limit of the clamp warning
    std::uint64_t clamps_logged = 0;                       // targets_clamped at that warning
  };
  // The stamped age of a pose, classified (the warning says what is known).
  enum class StampTrust { kTrusted, kUnstamped, kStale, kAhead, kOffset };
  std::int64_t NowNs() const;
  // When 'p' was captured, in NowNs() time, from its stamp (the writer's wall clock): it
  // arrived at 'now'. A stamp further from this host's clock than the odometry gap is not
  // trusted (warned): the pose counts as captured at its arrival.
  std::int64_t CaptureNs(const wire::Pose& p, std::int64_t now);
  void TakeInputs(std::int64_t now);
  void ClampTarget(std::int32_t id, Robot& r, const Vec2& asked);
  void Control(std::int64_t now);
  // Why 'r' must not drive now (kNone: it may), judged on its pose estimate 'pose'.
  StopReason StopCheck(std::int32_t id, Robot& r, const RobotStatus& st,
                       const std::optional<Pose2>& pose, const WheelCommand& wanted,
                       std::int64_t now);
  void PublishTelemetry();

  dds::NodeContext& ctx_;
  MotionParams motion_;
  std::map<std::int32_t, Robot> robots_;
  std::optional<Vec2> beetle_;
  std::int64_t beetle_ns_ = -1;
  std::uint64_t rejected_ = 0;
  std::uint32_t pose_ids_ = 0;  // poses of robots 1..pose_ids_ (and the insect) are taken
  std::int64_t odometry_gap_ns_;
  std::map<StampTrust, std::uint64_t> untrusted_stamps_;  // poses per kind of distrust
  std::deque<std::int64_t> recent_ages_;                  // stamped ages of the last poses
  Geofence fence_;         // a robot outside only turns or moves back in
  Geofence target_fence_;  // targets are clamped into it: fence_ inset by the tolerance
  std::chrono::steady_clock::time_point start_;
  dds::Reader<wire::Action> actions_;
  dds::Reader<wire::Pose> poses_;
  dds::EStopWatch estop_;  // brids/estop, brids/operator CLEAR_ESTOP
  dds::Writer<wire::Telemetry> telemetry_;
  dds::WaitSet waitset_;
};

}  // namespace brids::bridge
