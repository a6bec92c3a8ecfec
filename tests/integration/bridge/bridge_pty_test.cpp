// The bridge against the e-puck emulator over REAL pseudo-terminals (and loopback TCP for the
// e-puck2 WiFi): every protocol's cycle, garbage/truncation, link drop and recovery, and the
// brids_bridge process driven over DDS (domain ids 150..159): reaching a target, the watchdog
// after commands stop and after poses stop, the e-stop latch, SIGTERM.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <thread>

#include "bridge/emulator/emulator_server.hpp"
#include "bridge/link/robot_worker.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"

extern char** environ;

namespace brids::bridge {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Waits for 'pred' until 'timeout'; returns whether it became true.
bool WaitUntil(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return pred();
}

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/brids_bridge_XXXXXX";
    path_ = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  [[nodiscard]] std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

config::Bridge FastBridge() {
  config::Bridge b;
  b.mutable_timeouts()->set_reconnect_backoff_s(0.05);
  b.mutable_timeouts()->set_reconnect_backoff_max_s(0.2);
  return b;
}

struct ProtocolCase {
  config::RobotLink::Protocol protocol;
  bool tcp;
};

class EveryProtocol : public ::testing::TestWithParam<ProtocolCase> {};

TEST_P(EveryProtocol, CommandsReachTheMotorsAndSensorsComeBack) {
  TempDir dir;
  emulator::EmulatorOptions o;
  o.robot_id = 4;
  o.protocol = GetParam().protocol;
  config::RobotLink link;
  link.set_robot_id(4);
  link.set_protocol(GetParam().protocol);
  if (GetParam().tcp) {
    o.tcp_port = 0;
  } else {
    o.pty_link = dir.File("epuck");
  }
  emulator::EmulatorServer emu(o);
  if (GetParam().tcp) {
    link.set_kind(config::RobotLink::TCP);
    link.set_port(static_cast<unsigned>(emu.tcp_port()));
  } else {
    link.set_device(o.pty_link);
  }
  RobotWorker worker(link, FastBridge());
  worker.Start();
  auto drive = [&](WheelCommand c) {
    return WaitUntil(
        [&] {
          worker.Command(c);
          return emu.wheel_speeds() == std::pair<int, int>(c.left, c.right);
        },
        2000ms);
  };
  ASSERT_TRUE(drive({300, -200})) << worker.status().last_error;
  ASSERT_TRUE(WaitUntil([&] { return worker.status().cycles_ok >= 5; }, 2000ms));
  const RobotStatus st = worker.status();
  ASSERT_TRUE(st.sensors && st.sensors->proximity && st.sensors->steps);
  EXPECT_EQ((*st.sensors->proximity)[0], 40);
  EXPECT_EQ((*st.sensors->proximity)[7], 47);
  if (GetParam().protocol >= config::RobotLink::EPUCK2_SERCOM_V2) {
    ASSERT_TRUE(st.sensors->battery_raw);
    EXPECT_EQ(*st.sensors->battery_raw, 3600);
  }
  EXPECT_EQ(st.rejections, 0U) << worker.protocol_name();
  EXPECT_LT(st.reply_latency_ms, 50.0);
  // The robot turned and its counters moved (left forward, right backward).
  const auto steps = *st.sensors->steps;
  EXPECT_GT(static_cast<std::int16_t>(steps[0]), 0);
  EXPECT_LT(static_cast<std::int16_t>(steps[1]), 0);
  // Stop() stops the motors.
  worker.Stop();
  EXPECT_TRUE(WaitUntil([&] { return emu.wheel_speeds() == std::pair<int, int>(0, 0); }, 500ms));
}

INSTANTIATE_TEST_SUITE_P(Bridge, EveryProtocol,
                         ::testing::Values(ProtocolCase{config::RobotLink::EPUCK1_ASCII, false},
                                           ProtocolCase{config::RobotLink::EPUCK1_BINARY, false},
                                           ProtocolCase{config::RobotLink::EPUCK2_SERCOM_V2, false},
                                           ProtocolCase{config::RobotLink::EPUCK2_WIFI, true}),
                         [](const auto& tp) {
                           return config::RobotLink::Protocol_Name(tp.param.protocol);
                         });

class NoisyLink : public ::testing::TestWithParam<config::RobotLink::Protocol> {};

TEST_P(NoisyLink, GarbageAndDroppedBytesAreSkippedAndTheLinkResynchronises) {
  TempDir dir;
  emulator::EmulatorOptions o;
  o.protocol = GetParam();
  o.pty_link = dir.File("noisy");
  o.garbage_probability = 0.01;
  o.drop_probability = 0.005;
  o.seed = 7;
  emulator::EmulatorServer emu(o);
  config::RobotLink link;
  link.set_robot_id(1);
  link.set_protocol(GetParam());
  link.set_device(o.pty_link);
  config::Bridge b = FastBridge();
  b.mutable_timeouts()->set_reply_timeout_s(0.03);
  b.mutable_timeouts()->set_timeouts_until_down(1000);
  RobotWorker worker(link, b);
  worker.Start();
  ASSERT_TRUE(WaitUntil(
      [&] {
        worker.Command({100, 100});
        return worker.status().cycles_ok >= 40 && worker.status().rejections > 0;
      },
      5000ms))
      << worker.status().cycles_ok << " cycles, " << worker.status().rejections << " rejections";
  EXPECT_EQ(emu.wheel_speeds(), (std::pair<int, int>(100, 100)));
  // Clean again: the link resynchronises — 10 cycles in a row succeed. (A run of clean cycles,
  // not "no failure ever after": a reply still in flight when the faults stop may be garbled,
  // and on a loaded machine a 30 ms reply deadline can pass; either restarts the count.)
  emu.SetFaults(0, 0);
  RobotStatus run_start = worker.status();
  ASSERT_TRUE(WaitUntil(
      [&] {
        worker.Command({100, 100});
        const RobotStatus now = worker.status();
        if (now.failed_replies + now.timeouts != run_start.failed_replies + run_start.timeouts) {
          run_start = now;
        }
        return now.cycles_ok >= run_start.cycles_ok + 10;
      },
      3000ms))
      << "no 10 clean cycles in a row: " << worker.status().failed_replies << " failed replies, "
      << worker.status().timeouts << " timeouts";
}

INSTANTIATE_TEST_SUITE_P(Bridge, NoisyLink,
                         ::testing::Values(config::RobotLink::EPUCK1_ASCII,
                                           config::RobotLink::EPUCK1_BINARY,
                                           config::RobotLink::EPUCK2_SERCOM_V2),
                         [](const auto& tp) { return config::RobotLink::Protocol_Name(tp.param); });

TEST(LinkRecovery, ReconnectsAfterTheEmulatorDropsAndReopensThePty) {
  TempDir dir;
  emulator::EmulatorOptions o;
  o.pty_link = dir.File("drop");
  o.board_link = dir.File("board");
  emulator::EmulatorServer emu(o);
  config::RobotLink link;
  link.set_robot_id(1);
  link.set_device(o.pty_link);
  link.set_actuator_device(o.board_link);
  RobotWorker worker(link, FastBridge());
  worker.SetActuators({true, false, true, false, false});
  worker.Start();
  ASSERT_TRUE(WaitUntil(
      [&] {
        worker.Command({200, 200});
        return emu.wheel_speeds().first == 200;
      },
      2000ms));
  ASSERT_TRUE(WaitUntil(
      [&] {
        return emu.board_state() == board::State{true, false, true, false, false};
      },
      2000ms));
  const std::string first_slave = emu.slave_path();
  emu.DropLink(300ms);
  ASSERT_TRUE(WaitUntil(
      [&] {
        worker.Command({200, 200});
        return worker.status().state == LinkState::kDown;
      },
      1000ms));
  EXPECT_EQ(emu.wheel_speeds().first, 200);  // the real robot keeps its last speed...
  ASSERT_TRUE(WaitUntil(
      [&] {
        worker.Command({-150, 150});
        return worker.status().connects >= 2 && emu.wheel_speeds().first == -150;
      },
      3000ms))
      << worker.status().last_error;
  EXPECT_FALSE(first_slave.empty());  // (the kernel may hand out the same pts number again)
  worker.Stop();
  EXPECT_TRUE(WaitUntil([&] { return emu.wheel_speeds() == std::pair<int, int>(0, 0); }, 500ms));
  EXPECT_TRUE(WaitUntil([&] { return emu.board_state() == board::State{}; }, 500ms));
}

// ---- the brids_bridge process ------------------------------------------------------------

class BridgeProcess {
 public:
  BridgeProcess(const std::string& config, int domain) {
    const std::string exe = std::string(BRIDS_BINARY_DIR) + "/bin/brids_bridge";
    const std::string d = std::to_string(domain);
    std::vector<std::string> args{exe, "--config", config, "--domain", d, "--log-level", "warn"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (::posix_spawn(&pid_, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
  }
  ~BridgeProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  int Terminate() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  [[nodiscard]] pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

emulator::EmulatorOptions OneRobotAt100(const TempDir& dir) {
  emulator::EmulatorOptions o;
  o.pty_link = dir.File("epuck1");
  o.start = Pose2{{100, 100}, 0};
  return o;
}

std::string OneRobotConfig(const TempDir& dir) {
  const std::string cfg = dir.File("bridge.pbtxt");
  std::ofstream(cfg) << "bridge { robot { robot_id: 1 device: \"epuck1\" protocol: EPUCK1_ASCII }\n"
                        "  timeouts { reconnect_backoff_s: 0.05 } }\n";
  return cfg;
}

dds::QosOptions Strength(std::int32_t s) {
  dds::QosOptions q;
  q.ownership_strength = s;
  return q;
}

// One emulated e-puck (BTcom ASCII on a pty, at (100, 100) facing +x), the brids_bridge process
// driving it on 'domain', and this process's pose and action writers.
struct OneRobotBridge {
  explicit OneRobotBridge(int domain_id)
      : emu(OneRobotAt100(dir)),
        domain(domain_id, dds::CycloneXml(config::Network())),
        participant(domain, "bridge-test"),
        poses(participant, dds::kPoseTopic, dds::QosOptions{}),
        actions(participant, dds::kActionTopic, Strength(10)),
        bridge(OneRobotConfig(dir), domain_id) {}
  // The bridge runs and reads this process's poses and actions.
  [[nodiscard]] bool Matched() {
    return bridge.pid() > 0 && actions.WaitForReaders(1, dds::In(10s)) &&
           poses.WaitForReaders(1, dds::In(5s));
  }
  TempDir dir;
  emulator::EmulatorServer emu;
  dds::Domain domain;
  dds::Participant participant;
  dds::Writer<wire::Pose> poses;
  dds::Writer<wire::Action> actions;
  BridgeProcess bridge;
};

TEST(BridgeNode, DrivesToTargetAndStopsOnWatchdogEStopAndShutdown) {
  OneRobotBridge rig(150);
  ASSERT_TRUE(rig.Matched());
  auto& emu = rig.emu;
  auto& poses = rig.poses;
  auto& actions = rig.actions;
  auto& bridge = rig.bridge;
  dds::Writer<wire::EStop> estops(rig.participant, dds::kEStopTopic, dds::QosOptions{});
  dds::Writer<wire::OperatorCommand> ops(rig.participant, dds::kOperatorTopic, dds::QosOptions{});
  ASSERT_TRUE(estops.WaitForReaders(1, dds::In(5s)));
  ASSERT_TRUE(ops.WaitForReaders(1, dds::In(5s)));

  bool send_poses = true, send_actions = true;
  double tx = 300, ty = 200;
  auto pump = [&](std::chrono::milliseconds for_at_least, const std::function<bool()>& until) {
    const auto deadline = Clock::now() + for_at_least;
    auto next_action = Clock::now();
    while (Clock::now() < deadline) {
      if (send_poses) {
        const Pose2 p = emu.true_pose();
        poses.Write({.entity_id = 1,
                     .x_mm = p.position.x(),
                     .y_mm = p.position.y(),
                     .theta_rad = p.theta,
                     .stamp_ns = dds::StampNowNs()});
      }
      if (send_actions && Clock::now() >= next_action) {
        actions.Write({.agent_id = 1, .action_index = -1, .target_x_mm = tx, .target_y_mm = ty});
        next_action += 100ms;  // 10 Hz
      }
      if (until && until()) return true;
      std::this_thread::sleep_for(20ms);  // 50 Hz poses, like the camera
    }
    return false;
  };
  auto distance = [&] { return (emu.true_pose().position - Vec2(tx, ty)).norm(); };
  auto stopped = [&] { return emu.wheel_speeds() == std::pair<int, int>(0, 0); };

  // Reaches the target within tolerance (5 mm + a pose period of travel).
  ASSERT_TRUE(pump(20s, [&] { return distance() < 12.0 && stopped(); })) << distance();

  // Watchdog after commands stop: motors stop within timeout + 100 ms.
  tx = 1500;
  ASSERT_TRUE(pump(3s, [&] { return !stopped(); }));
  send_actions = false;
  auto t0 = Clock::now();
  ASSERT_TRUE(pump(2s, stopped));
  EXPECT_LE(Clock::now() - t0, 400ms);
  EXPECT_GE(Clock::now() - t0, 250ms);  // not before the timeout (+ one action period slack)

  // Watchdog after poses stop.
  send_actions = true;
  ASSERT_TRUE(pump(3s, [&] { return !stopped(); }));
  send_poses = false;
  t0 = Clock::now();
  ASSERT_TRUE(pump(2s, stopped));
  EXPECT_LE(Clock::now() - t0, 400ms);

  // E-stop latches; a release sample does not clear it; CLEAR_ESTOP does.
  send_poses = true;
  ASSERT_TRUE(pump(3s, [&] { return !stopped(); }));
  estops.Write({.source_id = 9, .engaged = true, .reason = "test"});
  t0 = Clock::now();
  ASSERT_TRUE(pump(2s, stopped));
  EXPECT_LE(Clock::now() - t0, 200ms);
  estops.Write({.source_id = 9, .engaged = false, .reason = "release?"});
  EXPECT_FALSE(pump(600ms, [&] { return !stopped(); }));
  ops.Write({.command = wire::OperatorCommandKind::kClearEstop, .source_id = 9});
  ASSERT_TRUE(pump(2s, [&] { return !stopped(); }));

  // SIGTERM stops the motors and exits 0.
  EXPECT_EQ(bridge.Terminate(), 0);
  EXPECT_TRUE(WaitUntil(stopped, 300ms));
}

// Poses that arrive 200 ms after their capture (a slow camera or tracker, a loaded machine),
// stamped with the capture: the bridge carries each forward by the wheel steps since its
// stamp, so the robot stops at its target instead of driving on by the latency's travel
// (~20 mm at the wheel limit) while its pose says it is not there yet.
TEST(BridgeNode, LatePosesStillStopTheRobotAtItsTarget) {
  constexpr auto kLatency = 200ms;
  OneRobotBridge rig(151);
  ASSERT_TRUE(rig.Matched());

  struct Captured {
    Clock::time_point at;
    std::int64_t stamp_ns;
    Pose2 pose;
  };
  std::deque<Captured> camera;  // what the camera saw, delivered kLatency later
  const Vec2 target(300, 100);
  double farthest = 0;  // the true pose's furthest x
  const auto deadline = Clock::now() + 20s;
  auto next_pose = Clock::now(), next_action = Clock::now();
  std::optional<Clock::time_point> settled;
  while (Clock::now() < deadline && (!settled || Clock::now() - *settled < 1s)) {
    const Pose2 now_pose = rig.emu.true_pose();
    farthest = std::max(farthest, now_pose.position.x());
    camera.push_back({Clock::now(), dds::StampNowNs(), now_pose});
    if (Clock::now() >= next_pose) {
      while (camera.size() > 1 && camera[1].at <= Clock::now() - kLatency) camera.pop_front();
      if (camera.front().at <= Clock::now() - kLatency) {
        const Captured& c = camera.front();
        rig.poses.Write({.entity_id = 1,
                         .x_mm = c.pose.position.x(),
                         .y_mm = c.pose.position.y(),
                         .theta_rad = c.pose.theta,
                         .stamp_ns = c.stamp_ns});
      }
      next_pose += 20ms;  // 50 Hz
    }
    if (Clock::now() >= next_action) {
      rig.actions.Write({.agent_id = 1,
                         .action_index = -1,
                         .target_x_mm = target.x(),
                         .target_y_mm = target.y()});
      next_action += 100ms;
    }
    const bool still = rig.emu.wheel_speeds() == std::pair<int, int>(0, 0) &&
                       (now_pose.position - target).norm() < 12.0;
    if (!still) settled.reset();
    if (still && !settled) settled = Clock::now();
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(settled) << "the robot did not come to rest at its target: at "
                       << rig.emu.true_pose().position.transpose();
  const double overshoot = farthest - target.x();
  std::printf(
      "late poses (%lld ms): the robot stopped %.1f mm from its target, overshoot %.1f mm\n",
      static_cast<long long>(kLatency.count()), (rig.emu.true_pose().position - target).norm(),
      overshoot);
  EXPECT_LE(overshoot, 8.0) << "the robot drove past its target";
  EXPECT_EQ(rig.bridge.Terminate(), 0);
}

}  // namespace
}  // namespace brids::bridge
