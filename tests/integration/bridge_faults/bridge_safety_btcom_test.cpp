// The bridge's safety checks (bridge/README.md "Safety") rerun against independent equipment:
// the brids_bridge process drives epuck_btcom.py (an e-puck1 with GCtronic's BTcom firmware,
// its own kinematics, tests/equipment) through pty_relay.py, and this test is the robot's pose
// source (a plain participant on brids/pose, no bridge or tracker code) and its agent. The
// wheels are judged only by epuck_btcom.py's own 'state' lines (what its firmware applied, on
// its clock, CLOCK_MONOTONIC); the poses this test publishes are computed from those lines too,
// or held frozen. The project's own emulator (bridge/emulator) shares the bridge's kinematics
// and protocol code, so a bug in either would hide from tests that use it
// (tests/integration/bridge/bridge_safety_test.cpp); here nothing is shared.
//   (a) poses frozen with fresh stamps while the robot drives: stopped within
//       bridge.tracking.agreement_timeout_s + 100 ms, STOP_TRACKING_DISAGREES on
//       brids/telemetry, one log sentence; driven again when the poses follow again, or on an
//       operator's CLEAR_ESTOP;
//   (b) targets beyond world.arena clamped and counted (the emulator never leaves the fence); a
//       robot outside the fence never driven further out;
//   (c) the pose stream killed: stopped within bridge.timeouts.watchdog_s + 100 ms.
// DDS domain 160 (every test of this file; RUN_SERIAL).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/bridge_faults/btcom_rig.hpp"

namespace brids::bridge {
namespace {

using namespace std::chrono_literals;
using equipment::BtcomLog;
using equipment::Child;
using equipment::Clock;
using equipment::MonotonicS;
using equipment::Rig;

constexpr int kDomain = 160;

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string Slurp(const std::string& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), {}};
}

struct Xy {
  double x = 0, y = 0;
};
double Distance(Xy a, Xy b) { return std::hypot(a.x - b.x, a.y - b.y); }

// epuck_btcom.py (start pose 'start_args': --x --y --theta) behind pty_relay.py (no faults),
// brids_bridge driving it with 'bridge_extra' added to its bridge section, and this process
// writing robot 1's poses and actions and reading its telemetry.
class Bench {
 public:
  Bench(const std::vector<std::string>& start_args, const std::string& protocol,
        const std::string& bridge_extra = "")
      : rig_({}, start_args),
        btcom_(rig_.emulator_log()),
        config_file_(WriteConfig(rig_.dir.File("bridge.pbtxt"), protocol, bridge_extra)),
        cfg_(config::LoadConfig(config_file_).config),
        domain_(kDomain, dds::CycloneXml(config::Network())),
        participant_(domain_, "bridge-safety-btcom-test"),
        poses_(std::in_place, participant_, dds::kPoseTopic),
        actions_(participant_, dds::kActionTopic),
        operator_(participant_, dds::kOperatorTopic),
        telemetry_(participant_, dds::kTelemetryTopic, Deep()),
        log_(rig_.dir.File("bridge.log")),
        bridge_({std::string(BRIDS_BINARY_DIR) + "/bin/brids_bridge", "--config", config_file_,
                 "--domain", std::to_string(kDomain)},
                log_) {}
  ~Bench() { EXPECT_EQ(bridge_.Terminate(), 0) << Log(); }

  [[nodiscard]] bool Ready() {
    return rig_.ready && bridge_.running() && actions_.WaitForReaders(1, dds::In(20s)) &&
           poses_->WaitForReaders(1, dds::In(10s)) && operator_.WaitForReaders(1, dds::In(10s)) &&
           equipment::WaitUntil(
               [&] {
                 btcom_.Poll();
                 return btcom_.has_state();
               },
               5s);
  }
  [[nodiscard]] const config::Config& cfg() const { return cfg_; }
  [[nodiscard]] std::string Log() const { return Slurp(log_); }
  BtcomLog& btcom() { return btcom_; }

  // The emulator's own latest position, and whether its wheels stand.
  [[nodiscard]] Xy at() const { return {btcom_.latest().x, btcom_.latest().y}; }
  [[nodiscard]] bool Stopped() const {
    return btcom_.latest().left == 0 && btcom_.latest().right == 0;
  }
  // The first emulator state after 't' (monotonic s) whose wheels stand / turn.
  [[nodiscard]] std::optional<BtcomLog::State> FirstStateAfter(double t, bool stopped) const {
    for (const auto& s : btcom_.states) {
      if (s.t > t && ((s.left == 0 && s.right == 0) == stopped)) return s;
    }
    return std::nullopt;
  }
  // Some emulator state after 't' has turning wheels.
  [[nodiscard]] bool DrivenAfter(double t) const { return FirstStateAfter(t, false).has_value(); }

  // What the pose source publishes: the emulator's pose (shifted by 'offset'), or 'frozen'.
  std::optional<BtcomLog::State> frozen;
  Xy offset;
  Xy target;
  // Every 20 ms: a pose of robot 1 (fresh stamp; the emulator's pose stamped with its state's
  // time) unless the pose writer is gone, an action toward 'target' every 100 ms, telemetry
  // kept; until 'until' holds (true) or 'limit' passed (false).
  bool Pump(std::chrono::milliseconds limit, const std::function<bool()>& until) {
    const auto deadline = Clock::now() + limit;
    while (Clock::now() < deadline) {
      btcom_.Poll();
      if (poses_ && btcom_.has_state()) {
        const BtcomLog::State& s = frozen ? *frozen : btcom_.latest();
        const double age_s = frozen ? 0.0 : std::max(0.0, MonotonicS() - s.t);
        poses_->Write({.entity_id = 1,
                       .x_mm = s.x + offset.x,
                       .y_mm = s.y + offset.y,
                       .theta_rad = s.theta,
                       .stamp_ns = dds::StampNowNs() - static_cast<std::int64_t>(age_s * 1e9)});
        last_pose_t = MonotonicS();
      }
      if (Clock::now() >= next_action_) {
        actions_.Write(
            {.agent_id = 1, .action_index = -1, .target_x_mm = target.x, .target_y_mm = target.y});
        ++actions_sent;
        next_action_ = Clock::now() + 100ms;
      }
      for (auto& t : telemetry_.Take()) {
        if (t.info.valid && t.data.robot_id == 1) telemetry.push_back(t.data);
      }
      if (until && until()) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  // The pose source is gone: its writer deleted, as with a killed tracker.
  void KillPoseStream() { poses_.reset(); }
  void ClearEstop() {
    operator_.Write({.command = wire::OperatorCommandKind::kClearEstop,
                     .source_id = 9,
                     .stamp_ns = dds::StampNowNs()});
  }
  [[nodiscard]] bool Reported(wire::RobotStopReason r) const {
    return !telemetry.empty() && telemetry.back().stop_reason == r;
  }

  std::vector<wire::Telemetry> telemetry;
  std::size_t actions_sent = 0;
  double last_pose_t = 0;  // monotonic s of the last pose written

 private:
  static dds::QosOptions Deep() {
    dds::QosOptions q;
    q.history_depth = 10000;
    return q;
  }
  static std::string WriteConfig(const std::string& file, const std::string& protocol,
                                 const std::string& extra) {
    std::ofstream(file) << "bridge { robot { robot_id: 1 device: \"robot1\" protocol: " << protocol
                        << " }\n  timeouts { reconnect_backoff_s: 0.05 }\n  " << extra << "\n}\n";
    return file;
  }

  Rig rig_;
  BtcomLog btcom_;
  std::string config_file_;
  config::Config cfg_;
  dds::Domain domain_;
  dds::Participant participant_;
  std::optional<dds::Writer<wire::Pose>> poses_;
  dds::Writer<wire::Action> actions_;
  dds::Writer<wire::OperatorCommand> operator_;
  dds::Reader<wire::Telemetry> telemetry_;
  std::string log_;
  Child bridge_;
  Clock::time_point next_action_ = Clock::now();
};

// Drives the robot from (100, 300) toward (400, 300) and freezes the poses (the emulator's
// last, stamps fresh) once it has gone 30 mm. Returns the freeze time (monotonic s) and checks
// that the wheels stopped within the tracking budget, per the emulator's own state.
double DriveThenFreeze(Bench& b) {
  const double budget_s = b.cfg().bridge().tracking().agreement_timeout_s() + 0.1;
  b.target = {400, 300};
  EXPECT_TRUE(b.Pump(10s, [&] { return b.at().x > 130; })) << b.Log();
  EXPECT_FALSE(b.Stopped());
  b.frozen = b.btcom().latest();
  const double frozen_at = MonotonicS();
  EXPECT_TRUE(b.Pump(3s, [&] { return b.FirstStateAfter(frozen_at, true).has_value(); }))
      << "the wheels still turn 3 s after the poses froze\n"
      << b.Log();
  const auto stop = b.FirstStateAfter(frozen_at, true);
  if (!stop) return frozen_at;
  std::printf(
      "frozen poses (epuck_btcom.py): the wheels stopped %.3f s after the freeze, %.1f mm "
      "driven blind (budget %.2f s)\n",
      stop->t - frozen_at, std::hypot(stop->x - b.frozen->x, stop->y - b.frozen->y), budget_s);
  EXPECT_LE(stop->t - frozen_at, budget_s);
  return frozen_at;
}

// (a) Frozen poses stop the robot; it stays stopped while they stay frozen (the commands keep
// coming), telemetry and one log sentence say why; when the poses follow the robot again it is
// driven again and reaches its target.
TEST(BridgeSafetyBtcom, FrozenPosesStopTheWheelsUntilThePosesFollowAgain) {
  Bench b({"--x", "100", "--y", "300", "--theta", "0"}, "EPUCK1_ASCII");
  ASSERT_TRUE(b.Ready()) << b.Log();
  DriveThenFreeze(b);
  const double stopped_at = MonotonicS();
  EXPECT_FALSE(b.Pump(1500ms, [&] { return b.DrivenAfter(stopped_at); }))
      << "driven again on frozen poses\n"
      << b.Log();
  ASSERT_TRUE(b.Reported(wire::RobotStopReason::kTrackingDisagrees)) << b.Log();
  EXPECT_GT(b.telemetry.back().tracking_error_mm,
            b.cfg().bridge().tracking().max_disagreement_mm());
  EXPECT_NE(b.telemetry.back().stop_detail.find("robot 1 stopped: over "), std::string::npos)
      << b.telemetry.back().stop_detail;
  EXPECT_EQ(Count(b.Log(), "robot 1 stopped: over "), 1u) << b.Log();
  // The poses follow the robot again.
  b.frozen.reset();
  const double follow_at = MonotonicS();
  ASSERT_TRUE(b.Pump(3s, [&] { return b.DrivenAfter(follow_at); })) << b.Log();
  const auto driven = b.FirstStateAfter(follow_at, false);
  std::printf("driven again %.3f s after the poses followed again\n", driven->t - follow_at);
  ASSERT_TRUE(b.Pump(20s, [&] { return b.Stopped() && Distance(b.at(), b.target) < 12; }))
      << "at " << b.at().x << ", " << b.at().y << "\n"
      << b.Log();
  EXPECT_NE(b.Log().find("robot 1: its tracked pose agrees with its wheel odometry again"),
            std::string::npos)
      << b.Log();
  EXPECT_EQ(Count(b.Log(), "robot 1 stopped: over "), 1u) << b.Log();
  EXPECT_TRUE(b.Reported(wire::RobotStopReason::kNone));
}

// (a) After the stop the poses come again but 150 mm off (a marker read at the wrong place):
// they never agree with the wheels, so the robot stays stopped, until an operator's
// CLEAR_ESTOP; then it is driven, and the poses moving with it keep it driven.
TEST(BridgeSafetyBtcom, FrozenPosesStopTheWheelsUntilAnOperatorClearsTheStop) {
  Bench b({"--x", "100", "--y", "300", "--theta", "0"}, "EPUCK1_ASCII");
  ASSERT_TRUE(b.Ready()) << b.Log();
  DriveThenFreeze(b);
  b.frozen.reset();
  b.offset = {0, 150};
  const double moved_at = MonotonicS();
  EXPECT_FALSE(b.Pump(1500ms, [&] { return b.DrivenAfter(moved_at); }))
      << "driven again on poses that disagree with the wheels\n"
      << b.Log();
  ASSERT_TRUE(b.Reported(wire::RobotStopReason::kTrackingDisagrees)) << b.Log();
  b.ClearEstop();
  const double cleared_at = MonotonicS();
  ASSERT_TRUE(b.Pump(3s, [&] { return b.DrivenAfter(cleared_at); })) << b.Log();
  const auto driven = b.FirstStateAfter(cleared_at, false);
  std::printf("CLEAR_ESTOP: driven again %.3f s after it was written\n", driven->t - cleared_at);
  EXPECT_NE(b.Log().find("robot 1: the tracking stop is cleared by the operator (CLEAR_ESTOP)"),
            std::string::npos)
      << b.Log();
  // Driven on: the poses move with the robot (their offset is constant).
  EXPECT_FALSE(b.Pump(1500ms, [&] { return b.Stopped() && Distance(b.at(), b.target) > 20; }))
      << b.Log();
  EXPECT_EQ(Count(b.Log(), "robot 1 stopped: over "), 1u) << b.Log();
}

// (b) Targets beyond the arena, as an agent sent them, on a binary link: clamped into the
// geofence (arena minus the robot radius and bridge.geofence_margin_mm: y >= 85, and the
// control tolerance further in), so the emulator's own position never leaves the fence; every
// clamped target counted on telemetry; the log says it once (then at most every 10 s).
TEST(BridgeSafetyBtcom, TargetsBeyondTheArenaAreClampedAndTheRobotStaysInTheFence) {
  Bench b({"--x", "150", "--y", "200", "--theta", std::to_string(-M_PI / 2)}, "EPUCK1_BINARY");
  ASSERT_TRUE(b.Ready()) << b.Log();
  const double fence_y =
      b.cfg().world().robot().body_radius_mm() + b.cfg().bridge().geofence_margin_mm();
  const double clamped_y = fence_y + b.cfg().bridge().control().tolerance_mm();
  for (const Xy t : {Xy{124, 3}, Xy{109, -55}}) {
    b.target = t;
    const Xy clamped{t.x, clamped_y};
    ASSERT_TRUE(b.Pump(20s, [&] { return b.Stopped() && Distance(b.at(), clamped) < 12; }))
        << "not at (" << clamped.x << ", " << clamped.y << "): at (" << b.at().x << ", " << b.at().y
        << ")\n"
        << b.Log();
    b.Pump(500ms, nullptr);  // stays there
  }
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& s : b.btcom().states) lowest = std::min(lowest, s.y);
  std::printf(
      "targets beyond the arena (epuck_btcom.py): its lowest y %.1f mm (fence %.0f mm), %zu "
      "states\n",
      lowest, fence_y, b.btcom().states.size());
  EXPECT_GE(lowest, fence_y - 3.0) << "the robot left the geofence";
  ASSERT_TRUE(b.Pump(2s,
                     [&] {
                       return !b.telemetry.empty() &&
                              b.telemetry.back().targets_clamped + 2 >= b.actions_sent;
                     }))
      << (b.telemetry.empty() ? 0 : b.telemetry.back().targets_clamped) << " of " << b.actions_sent;
  EXPECT_LE(b.telemetry.back().targets_clamped, b.actions_sent);
  const std::string log = b.Log();
  EXPECT_NE(log.find("robot 1: target (124, 3) mm is outside the geofence"), std::string::npos)
      << log;
  EXPECT_LE(Count(log, "is outside the geofence ("), 1 + b.actions_sent / 100) << log;
}

// (b) The robot stands outside the fence (x 50 < 85) facing the wall and its agent asks for a
// point beyond the wall: STOP_OUTSIDE_FENCE, one log line; the emulator never moves further
// out (its x never below 50); it only turns and comes back in, where it is driven as usual.
TEST(BridgeSafetyBtcom, ARobotOutsideTheFenceIsNeverDrivenFurtherOut) {
  Bench b({"--x", "50", "--y", "500", "--theta", std::to_string(M_PI)}, "EPUCK1_ASCII");
  ASSERT_TRUE(b.Ready()) << b.Log();
  b.target = {-100, 500};
  ASSERT_TRUE(b.Pump(5s, [&] { return b.Reported(wire::RobotStopReason::kOutsideFence); }))
      << b.Log();
  EXPECT_NE(b.telemetry.back().stop_detail.find("outside the geofence"), std::string::npos);
  ASSERT_TRUE(b.Pump(
      20s,
      [&] { return b.Stopped() && b.at().x > 80 && b.Reported(wire::RobotStopReason::kNone); }))
      << "at (" << b.at().x << ", " << b.at().y << ")\n"
      << b.Log();
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& s : b.btcom().states) lowest = std::min(lowest, s.x);
  std::printf("outside the fence (epuck_btcom.py): its lowest x %.2f mm (start 50), now %.1f\n",
              lowest, b.at().x);
  EXPECT_GE(lowest, 49.0) << "it was driven further out";
  EXPECT_EQ(Count(b.Log(), "robot 1 is at (50, 500) mm, outside the geofence"), 1u) << b.Log();
}

// (c) The pose stream killed (its writer gone, no pose after) while the robot drives at speed
// and its agent keeps commanding: the wheels stop within bridge.timeouts.watchdog_s + 100 ms of
// the last pose, by the emulator's own clock, and stay stopped (STOP_NO_POSE).
TEST(BridgeSafetyBtcom, AKilledPoseStreamStopsTheWheelsWithinTheWatchdog) {
  Bench b({"--x", "100", "--y", "900", "--theta", "0"}, "EPUCK1_ASCII");
  ASSERT_TRUE(b.Ready()) << b.Log();
  const double budget_s = b.cfg().bridge().timeouts().watchdog_s() + 0.1;
  b.target = {1500, 900};
  ASSERT_TRUE(b.Pump(10s, [&] { return b.at().x > 200; })) << b.Log();
  ASSERT_FALSE(b.Stopped());
  b.KillPoseStream();
  const double last_pose = b.last_pose_t;
  ASSERT_TRUE(b.Pump(3s, [&] { return b.FirstStateAfter(last_pose, true).has_value(); }))
      << "the wheels still turn 3 s after the last pose\n"
      << b.Log();
  const auto stop = b.FirstStateAfter(last_pose, true);
  std::printf(
      "killed pose stream (epuck_btcom.py): the wheels stopped %.3f s after the last pose "
      "(budget %.2f s)\n",
      stop->t - last_pose, budget_s);
  EXPECT_LE(stop->t - last_pose, budget_s);
  const double stopped_at = MonotonicS();
  EXPECT_FALSE(b.Pump(1s, [&] { return b.DrivenAfter(stopped_at); })) << b.Log();
  EXPECT_TRUE(b.Reported(wire::RobotStopReason::kNoPose)) << b.Log();
}

}  // namespace
}  // namespace brids::bridge
