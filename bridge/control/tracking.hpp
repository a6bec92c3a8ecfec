// Does a driven robot's tracked pose follow its wheels? A pose stream can stay fresh while it
// shows the wrong thing: a frozen camera image, a marker mapped to the wrong robot, a robot
// stuck against something (its stepper counters go on), a simulator that keeps a gone
// emulator's last pose. The watchdog only sees that poses come; MotionAgreement compares what
// the tracked poses say the robot did with what its wheel odometry says, over a sliding window,
// and latches a disagreement until they agree again. Time is passed in (ns), no DDS.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

#include "idl/config/bridge.pb.h"
#include "idl/core/geometry.hpp"
#include "simulator/kinematics/diff_drive.hpp"
#include "simulator/kinematics/odometry.hpp"

namespace brids::bridge {

struct AgreementParams {
  std::int64_t window_ns = 1'000'000'000;  // bridge.tracking.agreement_timeout_s
  double max_disagreement_mm = 40;         // bridge.tracking.max_disagreement_mm
  static AgreementParams FromConfig(const config::BridgeTracking& t);
};

// One comparison: the tracked poses captured at from_ns and to_ns against odometry between the
// same instants (its displacement turned into the world frame by the tracked heading at
// from_ns).
struct AgreementCheck {
  std::int64_t from_ns = 0, to_ns = 0;
  double tracked_mm = 0;   // how far the tracked pose moved
  double odometry_mm = 0;  // how far the wheels say the robot moved
  // max(|tracked displacement - odometry's|, |tracked turn - odometry's turn| * axle / 2): a
  // heading difference counts as the wheel travel that makes it.
  double error_mm = 0;
  [[nodiscard]] double seconds() const { return static_cast<double>(to_ns - from_ns) / 1e9; }
};

class MotionAgreement {
 public:
  enum class Change { kNone, kDisagrees, kAgreesAgain };

  MotionAgreement(const sim::DiffDriveParams& drive, AgreementParams params);
  // The wheel step counters sampled at 'sampled_ns' (non-decreasing), as PoseTracker::Steps.
  void Steps(std::uint16_t left, std::uint16_t right, std::int64_t sampled_ns);
  // A tracked pose captured at 'captured_ns'; one captured before the latest is ignored.
  void Tracked(const Pose2& p, std::int64_t captured_ns);
  // Once per control cycle. 'driven': the robot's wheels are commanded to turn (otherwise the
  // motion is not judged: a robot at rest may be moved by hand). Agreeing: the window restarts
  // at the latest tracked pose when the robot starts being driven; while driven, the tracked
  // poses of the last window (the latest captured no later than the last step sample, against
  // the one captured a window before it, or the oldest since the restart) are compared, and an
  // error above the limit latches the disagreement (kDisagrees). Disagreeing ('driven' is
  // ignored; the caller holds the wheels at zero): the latest pose is compared from the start
  // of the window that disagreed (the anchor), and it agrees again (kAgreesAgain, the
  // window restarts) once the error is at most half the limit: the tracked pose is back where
  // the wheels say the robot is.
  Change Update(bool driven);
  // An operator cleared it: agreeing again, the window restarts at the latest tracked pose.
  void Clear();
  [[nodiscard]] bool disagrees() const { return anchor_.has_value(); }
  // The last comparison made (error 0 before any).
  [[nodiscard]] const AgreementCheck& last() const { return last_; }
  [[nodiscard]] const AgreementParams& params() const { return params_; }

 private:
  struct Sample {
    std::int64_t ns;
    Pose2 pose;  // theta unwrapped (continuous)
  };
  struct Mark {
    Sample tracked;
    Pose2 odometry;  // odometry's pose at tracked.ns
  };
  void Restart();
  // Odometry's pose at 'ns' (interpolated between the samples around it; the first or last
  // beyond them).
  [[nodiscard]] Pose2 OdometryAt(std::int64_t ns) const;
  [[nodiscard]] AgreementCheck Compare(const Mark& from, const Mark& to) const;
  void Prune();

  AgreementParams params_;
  double half_axle_mm_;
  sim::Odometry odometry_;
  std::deque<Sample> odometry_samples_;  // odometry's pose at each step sample, oldest first
  std::deque<Sample> tracked_;           // tracked poses since the restart, oldest first
  std::optional<Mark> anchor_;           // disagreeing: the window start that last agreed
  bool driven_ = false;
  AgreementCheck last_;
};

}  // namespace brids::bridge
