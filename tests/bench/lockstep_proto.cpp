// brids_lockstep_proto_bench: the lockstep pattern alone, to measure what the levers of
// tests/bench/README.md would give before any node is changed. Not a test.
//
//   brids_lockstep_proto_bench --agents N [--frames F] [--delivery waitset|listener]
//                        [--poses separate|one] [--observers K] [--work-us W] [--domain D]
//
// One "simulator" (this process) and N "agent" processes (forked before any DDS entity exists,
// each its own domain and participant, loopback, the nodes' QoS profiles and Cyclone XML):
// frame k is published as the simulator node does (N+1 poses, flushed, then a Frame: --poses
// separate) or as ONE sample carrying every pose (--poses one; modelled with a QTable sample
// on a private topic, keep-last 1 reliable like brids/frame: the wire contract is unchanged);
// every agent takes it, picks its robot's and the insect's pose, spins W us (the decision) and
// writes an Action; the simulator publishes frame k+1 when it has all N actions of frame k.
// --delivery waitset: each process's main thread waits on a WaitSet (as the nodes do today);
// listener: the work runs in Cyclone's on_data_available listener, on the receive thread (one
// wake-up per hop instead of two). --observers K: K more processes that read every Frame on a
// WaitSet (the coordinator and the bench's observer). Prints
//   BENCH lockstep_proto agents=N delivery=... poses=... observers=K frame_period_us=...
// (the median of 10 blocks of frames after a warm-up of F/10 frames), and, over the same
// frames, for every thread of every process of the run, the voluntary context switches (a
// thread blocked, then was woken) and CPU time per frame: wakeups_per_frame, cpu_us_per_frame
// (task_usage.hpp). Those two are what the levers change, and unlike the period they hardly
// depend on what else the machine runs.
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"
#include "tests/bench/task_usage.hpp"

namespace {

namespace dds = brids::dds;
namespace wire = brids::wire;
using namespace std::chrono_literals;

constexpr dds::TopicDef<wire::Pose> kPose{"bench/proto/pose", dds::QosProfile::kPose};
constexpr dds::TopicDef<wire::Frame> kFrame{"bench/proto/frame", dds::QosProfile::kFrame};
constexpr dds::TopicDef<wire::QTable> kPosesFrame{"bench/proto/poses_frame",
                                                  dds::QosProfile::kFrame};
constexpr dds::TopicDef<wire::Action> kAction{"bench/proto/action", dds::QosProfile::kAction};

struct Options {
  std::uint32_t agents = 3, frames = 3000, observers = 0, domain = 44;
  std::string delivery = "waitset", poses = "separate";
  double work_us = 0;
  [[nodiscard]] bool listener() const { return delivery == "listener"; }
  [[nodiscard]] bool one() const { return poses == "one"; }
};

void Spin(double us) {
  if (us <= 0) return;
  const auto until = dds::Clock::now() + std::chrono::nanoseconds(static_cast<long>(us * 1e3));
  while (dds::Clock::now() < until) {
  }
}

std::string Xml(bool batch) {
  return dds::CycloneXml(brids::config::Network{}, std::nullopt, batch);
}

// Calls 'fn' from Cyclone's on_data_available listener of 'reader' (the receive thread).
template <typename Fn>
void OnData(dds_entity_t reader, Fn* fn) {
  dds_listener_t* l = dds_create_listener(fn);
  dds_lset_data_available(l, [](dds_entity_t, void* arg) { (*static_cast<Fn*>(arg))(); });
  dds::Check(dds_set_listener(reader, l), "dds_set_listener");
  dds_delete_listener(l);
}

// An agent: its robot's and the insect's pose of frame k, then its action for k.
int RunAgent(const Options& o, std::int32_t id) {
  dds::Domain domain(o.domain, Xml(false));
  dds::Participant participant(domain, "proto-agent");
  dds::Reader<wire::Pose> poses(participant, kPose);
  dds::Reader<wire::Frame> frames(participant, kFrame);
  dds::Reader<wire::QTable> one(participant, kPosesFrame);
  dds::QosOptions strength;
  strength.ownership_strength = dds::kLearnerStrength;
  dds::Writer<wire::Action> actions(participant, kAction, strength);
  std::atomic<bool> done{false};
  std::uint32_t missing = 0;
  auto act = [&](std::uint32_t frame, double x, double y) {
    Spin(o.work_us);
    wire::Action a;
    a.agent_id = id;
    a.frame = frame;
    a.target_x_mm = x;
    a.target_y_mm = y;
    actions.Write(a);
  };
  auto step = [&] {
    if (o.one()) {
      for (auto& s : one.Take()) {
        if (!s.info.valid) continue;
        if (s.data.n_states == 1) done = true;
        const auto& v = s.data.values;  // x, y of the insect, then of robots 1..N
        act(s.data.episode, v[2 * static_cast<std::size_t>(id)] - v[0], v[1]);
      }
      return;
    }
    for (auto& f : frames.Take()) {
      if (!f.info.valid) continue;
      if (f.data.terminated) done = true;
      double x = 0, y = 0;
      int seen = 0;
      for (auto& p : poses.Take()) {
        if (p.info.valid && p.data.frame == f.data.number &&
            (p.data.entity_id == id || p.data.entity_id == wire::kInsectEntityId)) {
          x += p.data.x_mm;
          y += p.data.y_mm;
          ++seen;
        }
      }
      if (seen != 2) ++missing;
      act(f.data.number, x, y);
    }
  };
  dds::WaitSet waitset(participant);
  if (o.listener()) {
    OnData(o.one() ? one.handle() : frames.handle(), &step);
  } else if (o.one()) {
    waitset.AttachData(one);
  } else {
    waitset.AttachData(frames);
  }
  const auto deadline = dds::In(300s);
  while (!done && dds::Clock::now() < deadline) {
    if (o.listener()) {
      std::this_thread::sleep_for(20ms);
    } else if (waitset.Wait(dds::In(1s))) {
      step();
    }
  }
  dds_set_listener(o.one() ? one.handle() : frames.handle(), nullptr);
  actions.WaitForAcks(dds::In(2s));
  if (missing > 0) std::fprintf(stderr, "agent %d: %u frames without their poses\n", id, missing);
  return done ? 0 : 1;
}

int RunObserver(const Options& o) {
  dds::Domain domain(o.domain, Xml(false));
  dds::Participant participant(domain, "proto-observer");
  dds::Reader<wire::Frame> frames(participant, kFrame);
  dds::Reader<wire::QTable> one(participant, kPosesFrame);
  dds::WaitSet waitset(participant);
  if (o.one()) {
    waitset.AttachData(one);
  } else {
    waitset.AttachData(frames);
  }
  for (const auto deadline = dds::In(300s); dds::Clock::now() < deadline;) {
    waitset.Wait(dds::In(1s));
    bool end = false;
    if (o.one()) {
      for (auto& s : one.Take()) end |= s.info.valid && s.data.n_states == 1;
    } else {
      for (auto& s : frames.Take()) end |= s.info.valid && s.data.terminated;
    }
    if (end) return 0;
  }
  return 1;
}

int RunSimulator(const Options& o, const std::vector<pid_t>& children, std::string& result) {
  dds::Domain domain(o.domain, Xml(true));
  dds::Participant participant(domain, "proto-simulator");
  dds::Writer<wire::Pose> poses(participant, kPose);
  dds::Writer<wire::Frame> frames(participant, kFrame);
  dds::Writer<wire::QTable> one(participant, kPosesFrame);
  dds::Reader<wire::Action> actions(participant, kAction);
  const std::uint32_t readers = o.agents + o.observers;
  const auto ready = dds::In(60s);
  if (!actions.WaitForWriters(o.agents, ready) || !poses.WaitForReaders(o.agents, ready) ||
      !frames.WaitForReaders(readers, ready) || !one.WaitForReaders(readers, ready)) {
    std::fprintf(stderr, "lockstep_proto: the agents did not all match within 60 s\n");
    return 1;
  }
  std::this_thread::sleep_for(200ms);  // the agents' side of the matches
  std::uint32_t frame = 0, acted = 0;
  std::vector<dds::Clock::time_point> at(o.frames + 1);
  std::mutex mutex;
  std::condition_variable finished;
  bool all_done = false;
  std::vector<pid_t> pids = children;
  pids.push_back(getpid());
  const std::uint32_t warm = o.frames / 10, block = (o.frames - warm) / 10;
  brids::bench::TaskUsage from, to;
  auto publish = [&] {
    if (frame == warm) from = brids::bench::UsageOf(pids);
    if (frame == warm + 10 * block) to = brids::bench::UsageOf(pids);
    at[frame] = dds::Clock::now();
    const bool last = frame == o.frames;
    if (o.one()) {
      wire::QTable t;
      t.episode = frame;
      t.n_states = last ? 1 : 0;
      t.values.assign(2 * (o.agents + 1), 0.0);
      for (std::size_t i = 0; i < t.values.size(); ++i) t.values[i] = frame + 0.5 * i;
      one.Write(t);
      one.Flush();
      return;
    }
    for (std::uint32_t i = 0; i <= o.agents; ++i) {
      wire::Pose p;
      p.entity_id = i == 0 ? wire::kInsectEntityId : static_cast<std::int32_t>(i);
      p.frame = frame;
      p.x_mm = frame + i;
      poses.Write(p);
    }
    poses.Flush();
    wire::Frame f;
    f.number = frame;
    f.terminated = last;
    frames.Write(f);
    frames.Flush();
  };
  auto collect = [&] {
    for (auto& s : actions.Take()) {
      if (s.info.valid && s.data.frame == frame) ++acted;
    }
    if (acted < o.agents) return;
    acted = 0;
    if (frame == o.frames) {
      std::lock_guard lock(mutex);
      all_done = true;
      finished.notify_all();
      return;
    }
    ++frame;
    publish();
  };
  dds::WaitSet waitset(participant);
  if (o.listener()) {
    OnData(actions.handle(), &collect);
  } else {
    waitset.AttachData(actions);
  }
  publish();
  const auto deadline = dds::In(300s);
  if (o.listener()) {
    std::unique_lock lock(mutex);
    finished.wait_until(lock, deadline, [&] { return all_done; });
  } else {
    while (!all_done && dds::Clock::now() < deadline) {
      if (waitset.Wait(dds::In(1s))) collect();
    }
  }
  dds_set_listener(actions.handle(), nullptr);
  if (!all_done) {
    std::fprintf(stderr, "lockstep_proto: stopped at frame %u of %u\n", frame, o.frames);
    return 1;
  }
  // Median over 10 blocks after a warm-up of a tenth of the frames.
  std::vector<double> periods;
  for (std::uint32_t b = 0; b < 10 && block > 0; ++b) {
    const auto begin = at[warm + b * block], end = at[warm + (b + 1) * block];
    periods.push_back(std::chrono::duration<double, std::micro>(end - begin).count() / block);
  }
  std::sort(periods.begin(), periods.end());
  char line[256];
  std::snprintf(line, sizeof line,
                "BENCH lockstep_proto agents=%u delivery=%s poses=%s observers=%u work_us=%.0f "
                "frame_period_us=%.1f wakeups_per_frame=%.1f cpu_us_per_frame=%.1f",
                o.agents, o.delivery.c_str(), o.poses.c_str(), o.observers, o.work_us,
                periods.empty() ? 0.0 : periods[periods.size() / 2],
                (to.switches - from.switches) / (10.0 * block),
                (to.cpu_ns - from.cpu_ns) / (10e3 * block));
  result = line;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"the lockstep pattern alone: frame period by delivery and pose layout"};
  Options o;
  app.add_option("--agents", o.agents)->check(CLI::Range(1, 200));
  app.add_option("--frames", o.frames)->check(CLI::Range(100, 1000000));
  app.add_option("--delivery", o.delivery)->check(CLI::IsMember({"waitset", "listener"}));
  app.add_option("--poses", o.poses)->check(CLI::IsMember({"separate", "one"}));
  app.add_option("--observers", o.observers)->check(CLI::Range(0, 10));
  app.add_option("--work-us", o.work_us, "busy time per agent decision (us)");
  app.add_option("--domain", o.domain)->check(CLI::Range(0, 232));
  CLI11_PARSE(app, argc, argv);
  std::fflush(stdout);
  std::vector<pid_t> children;
  for (std::uint32_t i = 0; i < o.agents + o.observers; ++i) {
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("fork");
      return 1;
    }
    if (pid == 0) {
      int rc = 1;
      try {
        rc = i < o.agents ? RunAgent(o, static_cast<std::int32_t>(i + 1)) : RunObserver(o);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "lockstep_proto child: %s\n", e.what());
      }
      std::fflush(nullptr);
      _exit(rc);
    }
    children.push_back(pid);
  }
  int rc = 1;
  std::string result;
  try {
    rc = RunSimulator(o, children, result);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lockstep_proto: %s\n", e.what());
  }
  for (const pid_t pid : children) {
    int status = 0;
    for (int i = 0; i < 100 && waitpid(pid, &status, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(50ms);
    }
    if (waitpid(pid, &status, WNOHANG) == 0) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      rc = 1;
    }
  }
  if (rc == 0) std::printf("%s\n", result.c_str());
  return rc;
}
