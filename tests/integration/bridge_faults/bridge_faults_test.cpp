// The bridge's robot link against independent test equipment (tests/equipment: an e-puck1
// BTcom emulator and a fault-injecting pty relay, Python 3, nothing shared with bridge/):
//   RobotWorker -> pty_relay.py -> epuck_btcom.py
// (a) replies delayed beyond the reply timeout are never taken for a later cycle's reply,
// (b) a binary link under delays close to the timeout never falls a cycle behind,
// (c) 20 % garbage on an ASCII link costs a garbled cycle, not a timeout or a reconnect,
// (d) after a 2 s silent outage the first command the robot gets is a stop, and the distance
//     it drove blind is bounded by bridge.control.max_blind_travel_mm.
// The emulator's --echo-prox puts the last D speeds into the proximity reply, so a reply
// says which command it answers. The process-level test (brids_bridge, DDS domain 110)
// checks the link state, counters and log lines on brids/telemetry.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bridge/link/robot_worker.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"
#include "tests/integration/bridge_faults/btcom_rig.hpp"

namespace brids::bridge {
namespace {

// Both e-puck generations: 41 mm wheels, 1000 motor steps per wheel turn (GCtronic e-puck
// datasheet): the test's own figure of one step along the floor (the bridge takes its own from
// world.robot, whose defaults are these).
constexpr double kEpuckStepMm = 3.14159265358979 * 41.0 / 1000.0;

using namespace std::chrono_literals;
using equipment::Child;
using equipment::Clock;
using equipment::Lines;
using equipment::Rig;
using equipment::WaitUntil;

config::RobotLink Link(const std::string& device, config::RobotLink::Protocol protocol) {
  config::RobotLink link;
  link.set_robot_id(1);
  link.set_device(device);
  link.set_protocol(protocol);
  return link;
}

// What the sensors of 'st' say their command was (--echo-prox), if they say.
std::optional<WheelCommand> Echo(const RobotStatus& st) {
  if (!st.sensors || !st.sensors->proximity) return std::nullopt;
  const auto& p = *st.sensors->proximity;
  return WheelCommand{static_cast<std::int16_t>(p[0] - 2048),
                      static_cast<std::int16_t>(p[1] - 2048)};
}

struct RunStats {
  std::uint64_t checked = 0;     // status snapshots right after a complete cycle
  std::uint64_t mismatched = 0;  // ... whose reply answered another command
  std::string first_mismatch;
  RobotStatus first, last;
};

// Drives 'worker' for 'how_long' with a command that changes every few ms (so consecutive
// cycles carry different speeds). A snapshot in state UP was taken right after a complete
// cycle: its sensors must echo its 'sent' command.
RunStats DriveChanging(RobotWorker& worker, std::chrono::milliseconds how_long) {
  RunStats r;
  r.first = worker.status();
  const auto end = Clock::now() + how_long;
  for (int k = 0; Clock::now() < end; ++k) {
    const auto v = static_cast<std::int16_t>(100 + (k * 7) % 600);
    worker.Command({v, static_cast<std::int16_t>(-v)});
    const RobotStatus st = worker.status();
    if (st.state == LinkState::kUp && st.cycles_ok != r.first.cycles_ok) {
      if (auto e = Echo(st)) {
        ++r.checked;
        if (!(*e == st.sent)) {
          if (r.mismatched++ == 0) {
            r.first_mismatch = "sent " + std::to_string(st.sent.left) + "," +
                               std::to_string(st.sent.right) + " but the reply answered " +
                               std::to_string(e->left) + "," + std::to_string(e->right);
          }
        }
      }
    }
    std::this_thread::sleep_for(3ms);
  }
  r.last = worker.status();
  return r;
}

std::string Counters(const RobotStatus& s) {
  return std::to_string(s.cycles_ok) + " ok, " + std::to_string(s.timeouts) + " timeouts, " +
         std::to_string(s.rejections) + " rejections, " + std::to_string(s.failed_replies) +
         " failed, " + std::to_string(s.connects) + " connects, state " + ToString(s.state);
}

class EveryEpuck1 : public ::testing::TestWithParam<config::RobotLink::Protocol> {};

// (a) 150 ms reply delay against the 100 ms reply timeout: every reply is late. None may be
// taken for a later cycle's reply; the link is not UP, and the timeouts are counted.
TEST_P(EveryEpuck1, RepliesLaterThanTheTimeoutAreNeverTakenForALaterCycle) {
  Rig rig({"--reply-delay-ms", "150"});
  ASSERT_TRUE(rig.ready);
  RobotWorker worker(Link(rig.link(), GetParam()), config::Bridge{});
  worker.Start();
  ASSERT_TRUE(WaitUntil([&] { return worker.status().connects >= 1; }, 3s));
  const RunStats r = DriveChanging(worker, 3s);
  std::printf("150 ms late replies, %s: %s; %llu snapshots checked\n",
              std::string(worker.protocol_name()).c_str(), Counters(r.last).c_str(),
              static_cast<unsigned long long>(r.checked));
  EXPECT_EQ(r.mismatched, 0U) << r.first_mismatch;
  EXPECT_EQ(r.last.cycles_ok, r.first.cycles_ok) << "a late reply was taken as a cycle's";
  EXPECT_GE(r.last.timeouts - r.first.timeouts, 5U);
  EXPECT_NE(r.last.state, LinkState::kUp);
}

INSTANTIATE_TEST_SUITE_P(BridgeFaults, EveryEpuck1,
                         ::testing::Values(config::RobotLink::EPUCK1_ASCII,
                                           config::RobotLink::EPUCK1_BINARY),
                         [](const auto& tp) { return config::RobotLink::Protocol_Name(tp.param); });

// (b) 40 ms each way plus up to 25 ms jitter: round trips around the 100 ms timeout, so some
// cycles time out and their replies come during the next. No reply is taken for the wrong
// cycle; when the delays stop, the link is UP at full rate at once.
TEST(BridgeFaults, BinaryLinkNeverFallsACycleBehind) {
  Rig rig({"--reply-delay-ms", "40", "--command-delay-ms", "40", "--jitter-ms", "25", "--faults",
           "0:5"});
  ASSERT_TRUE(rig.ready);
  RobotWorker worker(Link(rig.link(), config::RobotLink::EPUCK1_BINARY), config::Bridge{});
  worker.Start();
  ASSERT_TRUE(WaitUntil([&] { return worker.status().connects >= 1; }, 3s));
  const RunStats slow = DriveChanging(worker, 4s);
  std::printf("40-65 ms delays each way: %s; %llu snapshots checked\n", Counters(slow.last).c_str(),
              static_cast<unsigned long long>(slow.checked));
  EXPECT_EQ(slow.mismatched, 0U) << slow.first_mismatch;
  EXPECT_GE(slow.checked, 10U) << "no cycle completed under the delays: nothing was checked";
  EXPECT_GT(slow.last.timeouts, slow.first.timeouts) << "the delays did not reach the timeout";
  // The faults window ends 5 s after the relay started.
  std::this_thread::sleep_for(1500ms);
  const RunStats clean = DriveChanging(worker, 2s);
  std::printf("after the delays: %s; %llu snapshots checked\n", Counters(clean.last).c_str(),
              static_cast<unsigned long long>(clean.checked));
  EXPECT_EQ(clean.mismatched, 0U) << clean.first_mismatch;
  EXPECT_GE(clean.checked, 20U);
  EXPECT_GE(clean.last.cycles_ok - clean.first.cycles_ok, 70U) << "not at full rate (50 Hz)";
  EXPECT_EQ(clean.last.timeouts, clean.first.timeouts);
}

// (c) 20 % of the reply chunks get 1..3 random bytes: a garbled line ends its cycle at once
// (no timeout) and is not a dead link (no reconnect).
TEST(BridgeFaults, GarbageOnAnAsciiLinkCostsCyclesNotTimeoutsOrReconnects) {
  constexpr auto kRun = 6s;
  Rig rig({"--garbage", "0.2"});
  ASSERT_TRUE(rig.ready);
  RobotWorker worker(Link(rig.link(), config::RobotLink::EPUCK1_ASCII), config::Bridge{});
  worker.Start();
  ASSERT_TRUE(WaitUntil([&] { return worker.status().connects >= 1; }, 3s));
  const RobotStatus a = worker.status();
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(kRun);
  worker.Command({200, 200});
  const RobotStatus b = worker.status();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double rate = static_cast<double>(b.cycles_ok - a.cycles_ok) / s;
  const auto garbage = Lines(rig.relay_log(), "counts");
  std::printf("20%% garbage, ASCII: %.1f cycles/s, %llu reconnects, %llu timeouts in %.1f s (%s)\n",
              rate, static_cast<unsigned long long>(b.connects - a.connects),
              static_cast<unsigned long long>(b.timeouts - a.timeouts), s,
              garbage.empty() ? "?" : garbage.back()[5].c_str());
  EXPECT_GE(rate, 35.0);
  EXPECT_LE(b.connects - a.connects, 1U);
  EXPECT_LE(b.timeouts - a.timeouts, 8U);
  EXPECT_GT(b.rejections, a.rejections);
}

// (d) A silent 2 s outage (a Bluetooth link gone quiet; the e-puck1 keeps its wheel speeds)
// while the robot drives at the wheel limit. The first command the robot gets after it is a
// stop; the distance it drove from the outage start until its wheels stopped (the emulator's
// own clock and pose) is within max_blind_travel_mm when that is set, and within what the
// wheel limit drives in the outage (the datasheet's step, kEpuckStepMm) when it is not.
struct OutageCase {
  config::RobotLink::Protocol protocol;
  double max_blind_travel_mm;  // 0: uncapped, at the wheel limit
  double outage_s;             // 0.35: ends while the bridge is still counting timeouts
};

class Outage : public ::testing::TestWithParam<OutageCase> {};

TEST_P(Outage, TheFirstCommandAfterASilentOutageIsAStopAndTheBlindTravelIsBounded) {
  const double outage_s = GetParam().outage_s;
  Rig rig({"--outage", "2.5:" + std::to_string(outage_s)});
  ASSERT_TRUE(rig.ready);
  config::Bridge b;
  b.mutable_control()->set_max_blind_travel_mm(GetParam().max_blind_travel_mm);
  b.mutable_control()->set_design_outage_s(outage_s);
  const auto wheel = static_cast<std::int16_t>(b.control().wheel_limit_steps_s());
  RobotWorker worker(Link(rig.link(), GetParam().protocol), b);
  worker.Start();
  ASSERT_TRUE(WaitUntil(
      [&] {
        worker.Command({wheel, wheel});
        return Lines(rig.relay_log(), "outage_end").size() == 1;
      },
      10s));
  // Some time after the outage for the stop and the drive again.
  const auto after = Clock::now() + 1500ms;
  while (Clock::now() < after) {
    worker.Command({wheel, wheel});
    std::this_thread::sleep_for(10ms);
  }
  worker.Stop();
  const double t_start = std::stod(Lines(rig.relay_log(), "outage_start").at(0).at(1));
  const double t_end = std::stod(Lines(rig.relay_log(), "outage_end").at(0).at(1));
  // The first wheel command after the outage.
  std::optional<std::vector<std::string>> first;
  for (const auto& c : Lines(rig.emulator_log(), "cmd")) {
    if (std::stod(c[1]) > t_end) {
      first = c;
      break;
    }
  }
  ASSERT_TRUE(first) << "the robot got no command after the outage";
  EXPECT_EQ((*first)[4], "0") << "first command after the outage: " << (*first)[3] << " "
                              << (*first)[4] << "," << (*first)[5];
  EXPECT_EQ((*first)[5], "0");
  // Where the robot was at the outage start, and where its wheels stopped.
  std::optional<std::pair<double, double>> at_start;
  std::optional<std::pair<double, double>> at_stop;
  double stop_t = 0, speed = 0;
  for (const auto& st : Lines(rig.emulator_log(), "state")) {
    const double t = std::stod(st[1]);
    const std::pair<double, double> xy{std::stod(st[2]), std::stod(st[3])};
    if (t <= t_start) {
      at_start = xy;
      speed = std::stod(st[5]);
    } else if (at_start && st[5] == "0" && st[6] == "0") {
      at_stop = xy;
      stop_t = t;
      break;
    }
  }
  ASSERT_TRUE(at_start && at_stop) << "no stop seen in the emulator's log";
  const double blind =
      std::hypot(at_stop->first - at_start->first, at_stop->second - at_start->second);
  // The bound from the test's own figures, not from the bridge's BlindWheelLimit (a bug there
  // must not move it): capped, the configured distance; uncapped, the wheel limit it drove at
  // times the datasheet's step along the floor for the outage and 250 ms to resume.
  const double bound = GetParam().max_blind_travel_mm > 0
                           ? GetParam().max_blind_travel_mm
                           : wheel * kEpuckStepMm * (outage_s + 0.25);
  std::printf(
      "%s, %.0f steps/s when the %.1f s outage began: drove %.1f mm blind, stopped "
      "%.0f ms after the outage ended (bound %.1f mm)\n",
      std::string(worker.protocol_name()).c_str(), speed, t_end - t_start, blind,
      (stop_t - t_end) * 1000, bound);
  EXPECT_GT(speed, 0) << "the robot was not driving when the outage began";
  EXPECT_LE(blind, bound);
}

INSTANTIATE_TEST_SUITE_P(BridgeFaults, Outage,
                         ::testing::Values(OutageCase{config::RobotLink::EPUCK1_ASCII, 0, 2.0},
                                           OutageCase{config::RobotLink::EPUCK1_BINARY, 60, 2.0},
                                           OutageCase{config::RobotLink::EPUCK1_ASCII, 0, 0.35}),
                         [](const auto& tp) {
                           return config::RobotLink::Protocol_Name(tp.param.protocol) +
                                  (tp.param.max_blind_travel_mm > 0 ? "_Capped"
                                                                    : "_AtTheWheelLimit") +
                                  (tp.param.outage_s < 1 ? "_ShortOutage" : "_2s");
                         });

// The brids_bridge process (DDS domain 110) with 150 ms late replies: brids/telemetry shows
// the link not UP with its timeouts and late replies counted, and the log names the causes.
TEST(BridgeFaults, TelemetryAndLogShowLateRepliesInsteadOfAnUpLink) {
  constexpr int kDomain = 110;
  Rig rig({"--reply-delay-ms", "150"});
  ASSERT_TRUE(rig.ready);
  const std::string cfg = rig.dir.File("bridge.pbtxt");
  std::ofstream(cfg) << "bridge { robot { robot_id: 1 device: \"robot1\" protocol: EPUCK1_ASCII }\n"
                        "  timeouts { link_log_period_s: 1 } }\n";
  dds::Domain domain(kDomain, dds::CycloneXml(config::Network()));
  dds::Participant participant(domain, "bridge-faults-test");
  dds::Reader<wire::Telemetry> telemetry(participant, dds::kTelemetryTopic);
  const std::string log = rig.dir.File("bridge.log");
  Child bridge({std::string(BRIDS_BINARY_DIR) + "/bin/brids_bridge", "--config", cfg, "--domain",
                std::to_string(kDomain), "--log-level", "warn"},
               log);
  ASSERT_TRUE(bridge.running());
  std::vector<wire::Telemetry> seen;
  const auto deadline = Clock::now() + 15s;
  while (Clock::now() < deadline) {
    for (auto& s : telemetry.Take()) {
      if (s.info.valid && s.data.robot_id == 1) seen.push_back(s.data);
    }
    if (!seen.empty() && seen.back().reply_timeouts >= 10 && seen.back().reconnects >= 1) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_FALSE(seen.empty()) << "no brids/telemetry from the bridge";
  const wire::Telemetry& last = seen.back();
  std::printf(
      "telemetry: state %d, %llu cycles ok, %llu timeouts, %llu rejected, %llu reconnects\n",
      static_cast<int>(last.link_state), static_cast<unsigned long long>(last.cycles_ok),
      static_cast<unsigned long long>(last.reply_timeouts),
      static_cast<unsigned long long>(last.rejected_replies),
      static_cast<unsigned long long>(last.reconnects));
  EXPECT_EQ(last.cycles_ok, 0U) << "a late reply was taken as a cycle's";
  EXPECT_GE(last.reply_timeouts, 10U);
  EXPECT_GE(last.reconnects, 1U);
  EXPECT_GT(last.rejected_replies, 0U);
  const auto up = std::count_if(seen.begin(), seen.end(), [](const wire::Telemetry& t) {
    return t.link_state == wire::LinkState::kUp;
  });
  EXPECT_EQ(up, 0) << "of " << seen.size() << " telemetry samples said UP";
  // The log: the first of each cause with its reason, then a summary.
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::ifstream in(log);
        const std::string text((std::istreambuf_iterator<char>(in)), {});
        return text.find("first of the reply timeouts") != std::string::npos &&
               text.find("first of the late replies flushed") != std::string::npos &&
               text.find("in the last") != std::string::npos;
      },
      5s))
      << "the bridge's log lacks the link's causes";
  EXPECT_EQ(bridge.Terminate(), 0);
}

}  // namespace
}  // namespace brids::bridge
