// The brids_bridge process against the e-puck emulator over a real pty, with the faults coming
// from a stand-in pose source written here (a plain participant on brids/pose, not the
// tracker): poses frozen while their stamps stay fresh, targets beyond the arena, a robot
// outside the geofence, stale and future stamps. The judge of the wheels is the emulator's own
// state (what the firmware applied), the judge of the reports the bridge's log and
// brids/telemetry. And the world-only simulator of "emulated real" drops a robot whose
// emulator left brids/robot_truth (lost, not frozen). DDS domains 114..117.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <thread>

#include "bridge/emulator/emulator_server.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::bridge {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using lockstep::Count;
using lockstep::Process;

// One emulated e-puck (BTcom ASCII on a pty at 'start'), the brids_bridge process driving it
// on 'domain' with the config's defaults, and this process as the robot's pose source and
// agent, reading brids/telemetry.
class SafetyRig {
 public:
  SafetyRig(const std::string& name, int domain_id, const Pose2& start)
      : dir_(lockstep::TestDir(name)),
        emu_(Options(dir_, start)),
        cfg_(WriteConfig(dir_, domain_id)),
        domain_(domain_id, dds::CycloneXml(cfg_.runtime().network())),
        participant_(domain_, "safety-test"),
        poses_(participant_, dds::kPoseTopic),
        actions_(participant_, dds::kActionTopic),
        telemetry_(participant_, dds::kTelemetryTopic, Deep()),
        bridge_(lockstep::NodeArgv("brids_bridge", dir_ / "bridge.pbtxt", {}), dir_ / "bridge.log",
                dir_) {}
  ~SafetyRig() { EXPECT_EQ(bridge_.Stop(dds::In(20s)), 0) << bridge_.Log(); }

  [[nodiscard]] bool Matched() {
    return actions_.WaitForReaders(1, dds::In(20s)) && poses_.WaitForReaders(1, dds::In(10s));
  }
  emulator::EmulatorServer& emu() { return emu_; }
  const config::Config& cfg() const { return cfg_; }
  std::string Log() const { return bridge_.Log(); }
  [[nodiscard]] bool Stopped() const { return emu_.wheel_speeds() == std::pair<int, int>(0, 0); }

  // The pose this source writes next: the emulator's true pose, or 'frozen' while set.
  std::optional<Pose2> frozen;
  Vec2 target{0, 0};
  // Writes a pose (fresh stamp, 50 Hz) and an action (10 Hz) until 'until' holds or 'limit'
  // passes; returns whether it held. Every telemetry sample is kept in 'telemetry'.
  bool Pump(std::chrono::milliseconds limit, const std::function<bool()>& until) {
    const auto deadline = Clock::now() + limit;
    while (Clock::now() < deadline) {
      const Pose2 p = frozen ? *frozen : emu_.true_pose();
      WritePose(p, dds::StampNowNs());
      if (Clock::now() >= next_action_) {
        actions_.Write({.agent_id = 1,
                        .action_index = -1,
                        .target_x_mm = target.x(),
                        .target_y_mm = target.y()});
        ++actions_sent;
        next_action_ = Clock::now() + 100ms;
      }
      TakeTelemetry();
      if (until && until()) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  void WritePose(const Pose2& p, std::int64_t stamp_ns) {
    poses_.Write({.entity_id = 1,
                  .x_mm = p.position.x(),
                  .y_mm = p.position.y(),
                  .theta_rad = p.theta,
                  .stamp_ns = stamp_ns});
  }
  void TakeTelemetry() {
    for (auto& s : telemetry_.Take()) {
      if (s.info.valid && s.data.robot_id == 1) telemetry.push_back(s.data);
    }
  }
  [[nodiscard]] bool Reported(wire::RobotStopReason r) const {
    return !telemetry.empty() && telemetry.back().stop_reason == r;
  }
  std::vector<wire::Telemetry> telemetry;
  std::size_t actions_sent = 0;

 private:
  static dds::QosOptions Deep() {
    dds::QosOptions q;
    q.history_depth = 10000;
    return q;
  }
  static emulator::EmulatorOptions Options(const std::filesystem::path& dir, const Pose2& start) {
    emulator::EmulatorOptions o;
    o.pty_link = (dir / "epuck1").string();
    o.start = start;
    return o;
  }
  // The bridge's config: one robot, every safety setting at its default.
  static config::Config WriteConfig(const std::filesystem::path& dir, int domain_id) {
    std::ofstream(dir / "bridge.pbtxt")
        << "runtime { domain_id: " << domain_id << " }\n"
        << "bridge { robot { robot_id: 1 device: \"epuck1\" protocol: EPUCK1_ASCII }\n"
           "  timeouts { reconnect_backoff_s: 0.05 } }\n";
    return config::LoadConfig(dir / "bridge.pbtxt").config;
  }

  std::filesystem::path dir_;
  emulator::EmulatorServer emu_;
  config::Config cfg_;
  dds::Domain domain_;
  dds::Participant participant_;
  dds::Writer<wire::Pose> poses_;
  dds::Writer<wire::Action> actions_;
  dds::Reader<wire::Telemetry> telemetry_;
  Process bridge_;
  Clock::time_point next_action_ = Clock::now();
};

// (a) The robot drives toward a target 300 mm away; the pose source freezes (the last pose,
// fresh stamps, as a frozen camera image). Within bridge.tracking.agreement_timeout_s + 100 ms
// the wheels stop, telemetry says STOP_TRACKING_DISAGREES, the log says it once in one
// sentence; the robot stays stopped while the poses are frozen and drives again (and reaches
// its target) once the poses follow the robot again. Domain 114.
TEST(BridgeSafety, FrozenPosesWithFreshStampsStopTheRobotUntilTheyFollowAgain) {
  SafetyRig rig("bridge_safety_frozen", 114, Pose2{{100, 300}, 0});
  ASSERT_TRUE(rig.Matched()) << rig.Log();
  const double timeout_s = rig.cfg().bridge().tracking().agreement_timeout_s();
  const auto budget =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s + 0.1));
  rig.target = Vec2(400, 300);
  ASSERT_TRUE(rig.Pump(10s, [&] { return rig.emu().true_pose().position.x() > 130; })) << rig.Log();
  ASSERT_FALSE(rig.Stopped());
  rig.frozen = rig.emu().true_pose();
  const auto frozen_at = Clock::now();
  ASSERT_TRUE(rig.Pump(3s, [&] { return rig.Stopped(); })) << rig.Log();
  const auto stop_after = Clock::now() - frozen_at;
  const double x_at_stop = rig.emu().true_pose().position.x();
  std::printf(
      "frozen poses: the wheels stopped %.3f s after the freeze (%.0f mm blind; budget "
      "%.1f s)\n",
      std::chrono::duration<double>(stop_after).count(), x_at_stop - rig.frozen->position.x(),
      timeout_s + 0.1);
  EXPECT_LE(stop_after, budget);
  // Stays stopped while the poses stay frozen (the commands keep coming).
  EXPECT_FALSE(rig.Pump(1500ms, [&] { return !rig.Stopped(); })) << rig.Log();
  ASSERT_TRUE(rig.Reported(wire::RobotStopReason::kTrackingDisagrees)) << rig.Log();
  EXPECT_GT(rig.telemetry.back().tracking_error_mm,
            rig.cfg().bridge().tracking().max_disagreement_mm());
  EXPECT_NE(rig.telemetry.back().stop_detail.find("robot 1 stopped: over "), std::string::npos)
      << rig.telemetry.back().stop_detail;
  const std::string log = rig.Log();
  EXPECT_EQ(Count(log, "robot 1 stopped: over "), 1u) << log;
  EXPECT_NE(log.find("its tracked pose moved "), std::string::npos) << log;
  // The poses follow the robot again: it is driven again and reaches its target.
  rig.frozen.reset();
  ASSERT_TRUE(rig.Pump(3s, [&] { return !rig.Stopped(); })) << rig.Log();
  ASSERT_TRUE(rig.Pump(20s, [&] {
    return rig.Stopped() && (rig.emu().true_pose().position - rig.target).norm() < 12;
  })) << rig.Log();
  EXPECT_NE(rig.Log().find("robot 1: its tracked pose agrees with its wheel odometry again"),
            std::string::npos)
      << rig.Log();
  EXPECT_EQ(Count(rig.Log(), "robot 1 stopped: over "), 1u) << rig.Log();
}

// (b) Targets beyond the arena, as an agent sent them: clamped onto the geofence (arena minus
// the robot radius 35 and the margin 50: y >= 85; the targets 5 mm further in), so the robot's true
// pose never leaves it; telemetry counts every clamped target; the log says it once (rate-limited).
// Domain 115.
TEST(BridgeSafety, TargetsOutsideTheArenaAreClampedOntoTheGeofence) {
  SafetyRig rig("bridge_safety_clamp", 115, Pose2{{150, 200}, -M_PI / 2});
  ASSERT_TRUE(rig.Matched()) << rig.Log();
  const double fence_y =
      rig.cfg().world().robot().body_radius_mm() + rig.cfg().bridge().geofence_margin_mm();  // 85
  // Clamped into the fence by the control tolerance (5 mm): a robot stopping within it of its
  // target stops inside the fence.
  const double clamped_y = fence_y + rig.cfg().bridge().control().tolerance_mm();
  double lowest = std::numeric_limits<double>::infinity();
  const auto track = [&] {
    lowest = std::min(lowest, rig.emu().true_pose().position.y());
    return false;
  };
  for (const Vec2& t : {Vec2(124, 3), Vec2(109, -55)}) {
    rig.target = t;
    const Vec2 clamped(t.x(), clamped_y);
    ASSERT_TRUE(rig.Pump(20s,
                         [&] {
                           track();
                           return rig.Stopped() &&
                                  (rig.emu().true_pose().position - clamped).norm() < 12;
                         }))
        << "not at " << clamped.transpose() << ": at " << rig.emu().true_pose().position.transpose()
        << "\n"
        << rig.Log();
    rig.Pump(500ms, track);  // stays there
  }
  std::printf("targets beyond the arena: the robot's lowest y %.1f mm (fence %.0f mm)\n", lowest,
              fence_y);
  EXPECT_GE(lowest, fence_y - 3.0) << "the robot left the geofence";
  // Telemetry counts them (every action sample carried an outside target).
  ASSERT_TRUE(rig.Pump(2s,
                       [&] {
                         return !rig.telemetry.empty() &&
                                rig.telemetry.back().targets_clamped >= rig.actions_sent - 2;
                       }))
      << rig.telemetry.back().targets_clamped << " of " << rig.actions_sent;
  EXPECT_LE(rig.telemetry.back().targets_clamped, rig.actions_sent);
  const std::string log = rig.Log();
  EXPECT_NE(log.find("robot 1: target (124, 3) mm is outside the geofence (x 85..2115, y "
                     "85..1715 mm), clamped to (124, 90) mm [1 targets clamped"),
            std::string::npos)
      << log;
  // Rate-limited: at most one line per 10 s.
  EXPECT_LE(Count(log, "is outside the geofence ("), 1 + rig.actions_sent / 100) << log;
}

// (c) The robot stands outside the geofence (x 50 < 85) facing the wall, and its agent asks for
// a point beyond the wall: it is held (STOP_OUTSIDE_FENCE on telemetry, one log line), never
// moves further out (its true x never drops below 50), only turns and comes back in to the
// fence, where it is driven as usual again. Domain 116.
TEST(BridgeSafety, ARobotOutsideTheGeofenceOnlyTurnsOrComesBackIn) {
  SafetyRig rig("bridge_safety_outside", 116, Pose2{{50, 500}, M_PI});
  ASSERT_TRUE(rig.Matched()) << rig.Log();
  rig.target = Vec2(-100, 500);
  double lowest = std::numeric_limits<double>::infinity();
  const auto track = [&] {
    lowest = std::min(lowest, rig.emu().true_pose().position.x());
    return false;
  };
  ASSERT_TRUE(rig.Pump(5s, [&] {
    track();
    return rig.Reported(wire::RobotStopReason::kOutsideFence);
  })) << rig.Log();
  EXPECT_NE(rig.telemetry.back().stop_detail.find("outside the geofence"), std::string::npos);
  ASSERT_TRUE(rig.Pump(20s,
                       [&] {
                         track();
                         return rig.Stopped() && rig.emu().true_pose().position.x() > 80 &&
                                rig.Reported(wire::RobotStopReason::kNone);
                       }))
      << "at " << rig.emu().true_pose().position.transpose() << "\n"
      << rig.Log();
  std::printf("outside the fence: the robot's lowest x %.1f mm (start 50), now at x %.1f mm\n",
              lowest, rig.emu().true_pose().position.x());
  EXPECT_GE(lowest, 49.0) << "it moved further out";
  EXPECT_EQ(Count(rig.Log(), "robot 1 is at (50, 500) mm, outside the geofence"), 1u) << rig.Log();
}

// (d) The stamp warning says what is known: one stale pose is stale (no word of clocks); a
// stamp in the future, and stamps consistently behind, suspect the clocks. Domain 117.
TEST(BridgeSafety, TheStampWarningTellsAStalePoseFromUnsynchronisedClocks) {
  SafetyRig rig("bridge_safety_stamps", 117, Pose2{{500, 500}, 0});
  ASSERT_TRUE(rig.Matched()) << rig.Log();
  rig.target = Vec2(500, 500);
  const Pose2 at{{500, 500}, 0};
  rig.Pump(300ms, nullptr);
  // Each special pose is the last one written until the bridge has said something of it (the
  // bridge keeps the latest pose of a robot: a fresh one right after would replace it).
  const auto said = [&](std::int64_t offset_ns, const std::vector<std::string>& parts) {
    rig.WritePose(at, dds::StampNowNs() + offset_ns);
    return dds::internal::PollUntil(
        [&] {
          const std::string log = rig.Log();
          return std::all_of(parts.begin(), parts.end(), [&](const std::string& p) {
            return log.find(p) != std::string::npos;
          });
        },
        dds::In(5s), 5ms);
  };
  ASSERT_TRUE(said(-1'016'000'000, {"pose of robot 1 is stale by "})) << rig.Log();
  const std::string log = rig.Log();
  const auto line = log.substr(log.find("pose of robot 1 is stale by"), 160);
  // 1016 ms plus its delivery (a few ms idle, more on a loaded machine; never half a second).
  const long stale_ms = std::stol(line.substr(std::string("pose of robot 1 is stale by ").size()));
  EXPECT_GE(stale_ms, 1016) << line;
  EXPECT_LT(stale_ms, 1516) << line;
  EXPECT_NE(line.find(" ms (its stamp), beyond the odometry gap: taken as captured when it "
                      "arrived"),
            std::string::npos)
      << line;
  EXPECT_EQ(log.find("clocks"), std::string::npos) << log;
  ASSERT_TRUE(said(1'500'000'000, {"pose of robot 1 is stamped 1", " ms ahead of this host's clock",
                                   "(are the hosts' clocks synchronised?)"}))
      << rig.Log();
  // Every pose 1.2 s behind: once they are the median of the last 25, the clocks are suspected.
  const std::string offset = " ms behind this host's clock (median of the last 25)";
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline && rig.Log().find(offset) == std::string::npos) {
    rig.WritePose(at, dds::StampNowNs() - 1'200'000'000);  // 50 Hz, as a camera
    std::this_thread::sleep_for(20ms);
  }
  const std::string log2 = rig.Log();
  const auto at_offset = log2.find(offset);
  ASSERT_NE(at_offset, std::string::npos) << log2;
  EXPECT_NE(log2.substr(at_offset - 30, 30).find("poses are stamped 1"), std::string::npos) << log2;
}

// The world-only simulator ("emulated real", not in the loop: it publishes brids/pose) with
// three emulators stood in by writers of this process: when robot 3's writer is deleted (its
// emulator gone), robot 3's pose is no longer published (one log line) while the others go on;
// a new writer brings it back. Before, its last pose was published for ever: frozen, fresh
// stamps. Domain 117 (after the stamp test; the safety tests run serially).
TEST(BridgeSafety, TheWorldOnlySimulatorDropsARobotWhoseEmulatorIsGone) {
  const auto dir = lockstep::TestDir("bridge_safety_world_only");
  const auto config = lockstep::kModeConfigs / "emulated_real.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=117", "runtime.auto_start=true",
                                           "perception.in_the_loop=false",
                                           "episode.iterations=100000"};
  lockstep::ModeObserver obs(config, overrides);
  lockstep::PoseLog poses(obs.participant);
  std::vector<std::unique_ptr<dds::Writer<wire::Pose>>> emulators;
  for (int k = 0; k < 3; ++k) {
    emulators.push_back(
        std::make_unique<dds::Writer<wire::Pose>>(obs.participant, dds::kRobotTruthTopic));
  }
  const auto write = [&](std::int32_t id) {
    emulators[static_cast<std::size_t>(id - 1)]->Write(
        {.entity_id = id, .x_mm = 300.0 * id, .y_mm = 500, .theta_rad = 0.5});
  };
  Process sim(lockstep::NodeArgv("brids_simulator", config, overrides, {"--world-only"}),
              dir / "simulator.log", dir);
  for (auto& e : emulators) ASSERT_TRUE(e->WaitForReaders(1, dds::In(30s))) << sim.Log();
  for (std::int32_t id = 1; id <= 3; ++id) write(id);
  const auto frames_of = [&](std::int32_t id) { return poses.history[id].size(); };
  const auto until = [&](const std::function<bool()>& done) {
    return dds::internal::PollUntil(
        [&] {
          poses.Poll();
          return done();
        },
        dds::In(30s), 2ms);
  };
  ASSERT_TRUE(until([&] { return frames_of(3) >= 3; })) << sim.Log();
  emulators[2].reset();  // robot 3's emulator is gone
  ASSERT_TRUE(
      sim.WaitForLog("robot 3: its emulator left brids/robot_truth, so its pose is no "
                     "longer published (lost)",
                     dds::In(20s)))
      << sim.Log();
  // Frames in flight pass; then 5 frames of robot 1 and none of robot 3.
  std::size_t mark = frames_of(1);
  ASSERT_TRUE(until([&] { return frames_of(1) >= mark + 2; })) << sim.Log();
  const std::size_t robot3 = frames_of(3);
  mark = frames_of(1);
  ASSERT_TRUE(until([&] { return frames_of(1) >= mark + 5 && frames_of(2) > 0; })) << sim.Log();
  EXPECT_EQ(frames_of(3), robot3) << "robot 3's pose is still published";
  EXPECT_EQ(Count(sim.Log(), "robot 3: its emulator left brids/robot_truth"), 1u) << sim.Log();
  // Its emulator is back: published again.
  emulators[2] = std::make_unique<dds::Writer<wire::Pose>>(obs.participant, dds::kRobotTruthTopic);
  ASSERT_TRUE(emulators[2]->WaitForReaders(1, dds::In(20s)));
  write(3);
  EXPECT_TRUE(until([&] { return frames_of(3) > robot3; })) << sim.Log();
  EXPECT_EQ(sim.Stop(dds::In(20s)), 0) << sim.Log();
}

}  // namespace
}  // namespace brids::bridge
