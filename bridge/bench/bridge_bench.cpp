// brids_bridge_bench (a benchmark, not a test): the bridge's link workers against emulated
// e-pucks on real ptys, in one process.
//  1. command -> motor latency: time from RobotWorker::Command() until the emulator's firmware
//     holds the new speed (includes waiting for the next 20 ms cycle), and the reply round
//     trip of a cycle (write -> reply parsed), per protocol;
//  2. robots served at a 10 Hz command rate: N emulators + N workers (cycle period 0.1 s) for
//     3 s; a robot is served when it completed >= 95 % of its cycles.
// The emulators run in the same process, so the figures include their CPU use.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include "bridge/emulator/emulator_server.hpp"
#include "bridge/link/robot_worker.hpp"

using namespace brids::bridge;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {
double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

void Latency(brids::config::RobotLink::Protocol protocol, const std::string& dir) {
  emulator::EmulatorOptions o;
  o.protocol = protocol;
  brids::config::RobotLink link;
  link.set_robot_id(1);
  link.set_protocol(protocol);
  if (protocol == brids::config::RobotLink::EPUCK2_WIFI) {
    o.tcp_port = 0;
  } else {
    o.pty_link = dir + "/lat";
  }
  emulator::EmulatorServer emu(o);
  if (o.tcp_port >= 0) {
    link.set_kind(brids::config::RobotLink::TCP);
    link.set_port(static_cast<unsigned>(emu.tcp_port()));
  } else {
    link.set_device(o.pty_link);
  }
  RobotWorker w(link, brids::config::Bridge());
  w.Start();
  std::vector<double> cmd_ms, rtt_ms;
  for (int i = 0; i < 150; ++i) {
    const auto speed = static_cast<std::int16_t>(100 + (i % 2) * 100);
    const auto t0 = Clock::now();
    while (emu.wheel_speeds().first != speed && Clock::now() - t0 < 1s) {
      w.Command({speed, speed});
      std::this_thread::sleep_for(100us);
    }
    cmd_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    rtt_ms.push_back(w.status().reply_latency_ms);
  }
  std::printf(
      "%-17s command->motor median %5.1f ms p95 %5.1f ms | reply round trip median %5.2f ms p95 "
      "%5.2f ms\n",
      std::string(w.protocol_name()).c_str(), Percentile(cmd_ms, 0.5), Percentile(cmd_ms, 0.95),
      Percentile(rtt_ms, 0.5), Percentile(rtt_ms, 0.95));
}

bool Serve(int n, const std::string& dir) {
  std::vector<std::unique_ptr<emulator::EmulatorServer>> emus;
  std::vector<std::unique_ptr<RobotWorker>> workers;
  brids::config::Bridge b;
  b.mutable_timeouts()->set_cycle_period_s(0.1);
  for (int i = 0; i < n; ++i) {
    emulator::EmulatorOptions o;
    o.robot_id = i % 99 + 1;
    o.pty_link = dir + "/r" + std::to_string(i);
    emus.push_back(std::make_unique<emulator::EmulatorServer>(o));
    brids::config::RobotLink link;
    link.set_robot_id(static_cast<unsigned>(o.robot_id));
    link.set_device(o.pty_link);
    workers.push_back(std::make_unique<RobotWorker>(link, b));
  }
  for (auto& w : workers) w->Start();
  std::this_thread::sleep_for(300ms);
  std::vector<std::uint64_t> start;
  for (auto& w : workers) start.push_back(w->status().cycles_ok);
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < 3s) {
    for (auto& w : workers) w->Command({200, 200});
    std::this_thread::sleep_for(100ms);  // 10 Hz command rate
  }
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  int served = 0;
  double worst = 1e9, latency = 0;
  for (std::size_t i = 0; i < workers.size(); ++i) {
    const double rate = static_cast<double>(workers[i]->status().cycles_ok - start[i]) / secs;
    worst = std::min(worst, rate);
    latency = std::max(latency, workers[i]->status().reply_latency_ms);
    if (rate >= 9.5) ++served;
  }
  std::printf(
      "%3d robots at 10 Hz: %3d served, slowest %.1f cycles/s, worst last round trip %.1f ms\n", n,
      served, worst, latency);
  return served == n;
}
}  // namespace

int main() {
  char tmpl[] = "/tmp/brids_bench_XXXXXX";
  const std::string dir = ::mkdtemp(tmpl);
  for (const auto p :
       {brids::config::RobotLink::EPUCK1_ASCII, brids::config::RobotLink::EPUCK1_BINARY,
        brids::config::RobotLink::EPUCK2_SERCOM_V2, brids::config::RobotLink::EPUCK2_WIFI}) {
    Latency(p, dir);
  }
  for (const int n : {1, 10, 25, 50, 100}) {
    if (!Serve(n, dir)) break;
  }
  std::filesystem::remove_all(dir);
  return 0;
}
