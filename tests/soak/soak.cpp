// brids_soak: a bounded soak run of the real nodes (brids_launch: the free-running simulator,
// N agents and the coordinator as separate processes over DDS on loopback, runtime.mode
// REAL_TIME, episodes back to back) for a fixed time, watched by an independent observer
// participant. Not a test: run it through tests/soak/soak.sh (./brids soak).
//
//   brids_soak --config deploy/config/sim_realtime.pbtxt [--seconds 600] [--agents 30]
//              [--rate 50] [--decision-hz 50] [--episode-s 20] [--warmup 30] [--sample-s 5]
//              [--domain 231] [--bin-dir DIR] [--work-dir DIR] [--set dotted.path=value ...]
//
// Each agent drives its own robot (robot ids = agent ids, Simulator(world, episode.agents)),
// so a frame carries N robot poses and the beetle's: --agents 30 is 31 poses per frame.
// Measured, printed at the end as one table and as `SOAK key=value` lines:
//  - memory: VmRSS of every node process (the launcher's children), of the launcher and of this
//    observer, every --sample-s; per node kind the RSS at the first sample after --warmup and
//    at the end, the growth, and the least-squares slope over the samples after the warm-up
//    (MiB/hour; mean and largest over the processes of a kind);
//  - missed frames: gaps in the brids/frame numbers and in every entity's brids/pose frame
//    numbers seen by this observer (the simulator numbers its frames consecutively, so a gap
//    is a sample that never arrived); late frames: intervals between consecutive frames'
//    stamps longer than 1.5 frame periods; the simulator's own count of late frames (its log
//    line "late by more than one period (K late frames)", written at the 1st, 101st, ... one);
//  - latency percentiles (p50/p90/p99/max): pose publication (Pose.stamp_ns) -> taken by this
//    observer (the system clock, same host); pose -> action: an Action's source timestamp minus
//    the stamp of the frame it answers (Action.frame; in REAL_TIME an agent decides every
//    decision period on its newest poses, so this includes how old they were);
//  - episodes started (brids/episode START) and completed (brids/episode_record), the load
//    average, the nodes' warning lines (and how many say a writer lost liveliness, "is gone").
// Every RSS sample also goes to WORK_DIR/rss.csv (t_s,pid,kind,rss_kib), the nodes' log lines to
// WORK_DIR/launch.log.
// Exit status: 0 report printed; 1 no frames observed, or brids_launch ended before the time
// was up (the report is printed then too); 2 bad flags or config.
#include <spdlog/fmt/fmt.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "idl/config/command_line.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"
#include "tests/procfs/procfs.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using brids::dds::Clock;

// Values (ms) whose quantiles are reported; nearest rank.
class Distribution {
 public:
  void Add(double v) {
    values_.push_back(static_cast<float>(v));
    sorted_ = false;
  }
  [[nodiscard]] std::size_t count() const { return values_.size(); }
  double Quantile(double q) {
    if (values_.empty()) return 0.0;
    if (!sorted_) std::sort(values_.begin(), values_.end());
    sorted_ = true;
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values_.size())));
    return values_[std::clamp<std::size_t>(rank, 1, values_.size()) - 1];
  }

 private:
  std::vector<float> values_;
  bool sorted_ = true;
};

double Ms(std::int64_t ns) { return static_cast<double>(ns) * 1e-6; }

// Frames and poses are numbered per episode from 0: counts the numbers that never arrived.
struct Sequence {
  std::uint32_t episode = 0;
  std::optional<std::uint32_t> last;
  // Records (episode, number); returns how many numbers before it were skipped.
  std::uint64_t See(std::uint32_t e, std::uint32_t n) {
    std::uint64_t missed = 0;
    if (e != episode || !last) {
      if (e > episode || !last) missed = n;  // a new episode starts at frame 0
    } else if (n > *last + 1) {
      missed = n - *last - 1;
    }
    if (e > episode || !last || (e == episode && n > *last)) {
      episode = e;
      last = n;
    }
    return missed;
  }
};

// What this participant sees on the bus.
class Observer {
 public:
  Observer(const brids::dds::Participant& p, double frame_period_s)
      : frame_period_ns_(frame_period_s * 1e9),
        poses_(p, brids::dds::kPoseTopic, Deep()),
        frames_(p, brids::dds::kFrameTopic, Deep()),
        actions_(p, brids::dds::kActionTopic, Deep()),
        records_(p, brids::dds::kEpisodeRecordTopic, Deep()),
        control_(p, brids::dds::kEpisodeTopic, Deep()),
        waitset_(p) {
    waitset_.AttachData(poses_);
    waitset_.AttachData(frames_);
    waitset_.AttachData(actions_);
    waitset_.AttachData(records_);
    waitset_.AttachData(control_);
  }

  void Poll(brids::dds::Deadline until) {
    waitset_.Wait(until);
    const std::int64_t now = brids::dds::StampNowNs();
    for (const auto& s : actions_.Take()) {
      if (s.info.valid) pending_actions_.push_back({s.data, s.info.source_timestamp_ns});
    }
    for (const auto& s : poses_.Take()) {
      if (!s.info.valid) continue;
      const auto& pose = s.data;
      ++poses;
      pose_latency.Add(Ms(now - pose.stamp_ns));
      pose_gaps += pose_seq_[pose.entity_id].See(pose.episode, pose.frame);
      frame_stamp_[Key(pose.episode, pose.frame)] = pose.stamp_ns;
    }
    for (const auto& s : frames_.Take()) {
      if (!s.info.valid) continue;
      const auto& f = s.data;
      ++frames;
      frame_gaps += frame_seq_.See(f.episode, f.number);
      if (f.terminated || f.truncated) ++final_frames;
      if (last_frame_ && last_frame_->episode == f.episode && f.number == last_frame_->number + 1) {
        const double interval = static_cast<double>(f.stamp_ns - last_frame_->stamp_ns);
        frame_interval.Add(interval * 1e-6);
        if (interval > 1.5 * frame_period_ns_) ++late_frames;
      }
      last_frame_ = f;
      frame_stamp_[Key(f.episode, f.number)] = f.stamp_ns;
    }
    for (const auto& s : records_.Take()) {
      if (s.info.valid) recorded.insert(s.data.episode);
    }
    for (const auto& s : control_.Take()) {
      if (s.info.valid && s.data.phase == brids::wire::EpisodePhase::kStart) {
        started.insert(s.data.episode);
      }
    }
    MatchActions(now);
  }

  std::uint64_t poses = 0, frames = 0, final_frames = 0, actions = 0, unmatched_actions = 0;
  std::uint64_t pose_gaps = 0, frame_gaps = 0, late_frames = 0;
  std::set<std::uint32_t> recorded, started;
  std::set<std::int32_t> acting;
  Distribution pose_latency, action_latency, frame_interval;

 private:
  static brids::dds::QosOptions Deep() {
    brids::dds::QosOptions deep;
    deep.history_depth = 1000;
    return deep;
  }
  static std::uint64_t Key(std::uint32_t episode, std::uint32_t frame) {
    return (static_cast<std::uint64_t>(episode) << 32) | frame;
  }
  // An action answers a frame whose poses were written before it; one taken before its
  // frame's poses waits here for them (up to 1 s). Stamps older than ~a minute are dropped.
  void MatchActions(std::int64_t now) {
    std::erase_if(pending_actions_, [&](const std::pair<brids::wire::Action, std::int64_t>& a) {
      const auto it = frame_stamp_.find(Key(a.first.episode, a.first.frame));
      if (it != frame_stamp_.end()) {
        ++actions;
        acting.insert(a.first.agent_id);
        action_latency.Add(Ms(a.second - it->second));
        return true;
      }
      if (now - a.second < 1'000'000'000) return false;
      ++unmatched_actions;
      return true;
    });
    while (frame_stamp_.size() > 4096) frame_stamp_.erase(frame_stamp_.begin());
  }

  double frame_period_ns_;
  brids::dds::Reader<brids::wire::Pose> poses_;
  brids::dds::Reader<brids::wire::Frame> frames_;
  brids::dds::Reader<brids::wire::Action> actions_;
  brids::dds::Reader<brids::wire::EpisodeRecord> records_;
  // Read so that the coordinator, waiting for runtime.observers on it, finds this reader.
  brids::dds::Reader<brids::wire::EpisodeControl> control_;
  brids::dds::WaitSet waitset_;
  std::map<std::int32_t, Sequence> pose_seq_;
  Sequence frame_seq_;
  std::optional<brids::wire::Frame> last_frame_;
  std::map<std::uint64_t, std::int64_t> frame_stamp_;  // (episode, frame) -> stamp
  std::vector<std::pair<brids::wire::Action, std::int64_t>> pending_actions_;
};

// VmRSS of every process of the run over time.
class MemoryLog {
 public:
  struct Kind {
    std::string kind;
    std::size_t processes = 0, samples = 0;  // samples: the fewest of one process
    double start_mib = 0, end_mib = 0, growth_mib = 0, slope_mib_h = 0;  // means per process
    double max_growth_mib = 0, max_slope_mib_h = 0;
  };

  // Appends every sample to 'csv' (t_s,pid,kind,rss_kib) as well.
  explicit MemoryLog(const fs::path& csv) : csv_(csv) { csv_ << "t_s,pid,kind,rss_kib\n"; }

  void Sample(pid_t launcher, double t_s) {
    std::vector<pid_t> pids = brids::procfs::Children(launcher);
    pids.push_back(launcher);
    pids.push_back(getpid());
    for (const pid_t pid : pids) {
      const long kib = brids::procfs::StatusKib(pid, "VmRSS");
      std::string kind = pid == getpid() ? "observer" : brids::procfs::NodeKind(pid);
      if (kib < 0 || kind.empty()) continue;
      csv_ << fmt::format("{:.1f},{},{},{}\n", t_s, pid, kind, kib);
      auto& s = series_[pid];
      s.kind = std::move(kind);
      s.points.emplace_back(t_s, static_cast<double>(kib) / 1024.0);
    }
  }

  // Per kind, over the samples at or after 'warmup_s' (all of them if fewer than two).
  [[nodiscard]] std::vector<Kind> Summary(double warmup_s) const {
    std::map<std::string, Kind> kinds;
    for (const auto& [pid, s] : series_) {
      std::vector<std::pair<double, double>> pts;
      for (const auto& p : s.points) {
        if (p.first >= warmup_s) pts.push_back(p);
      }
      if (pts.size() < 2) pts = s.points;
      Kind& k = kinds[s.kind];
      k.kind = s.kind;
      k.samples = k.processes == 0 ? pts.size() : std::min(k.samples, pts.size());
      ++k.processes;
      const double growth = pts.back().second - pts.front().second;
      const double slope = Slope(pts) * 3600.0;
      k.start_mib += pts.front().second;
      k.end_mib += pts.back().second;
      k.growth_mib += growth;
      k.slope_mib_h += slope;
      k.max_growth_mib = k.processes == 1 ? growth : std::max(k.max_growth_mib, growth);
      k.max_slope_mib_h = k.processes == 1 ? slope : std::max(k.max_slope_mib_h, slope);
    }
    std::vector<Kind> out;
    for (auto& [name, k] : kinds) {
      const auto n = static_cast<double>(k.processes);
      k.start_mib /= n;
      k.end_mib /= n;
      k.growth_mib /= n;
      k.slope_mib_h /= n;
      out.push_back(k);
    }
    return out;
  }

 private:
  struct Series {
    std::string kind;
    std::vector<std::pair<double, double>> points;  // (s since start, MiB)
  };
  // Least-squares slope of (t, v); 0 for fewer than two distinct times.
  static double Slope(const std::vector<std::pair<double, double>>& pts) {
    double mt = 0, mv = 0;
    for (const auto& [t, v] : pts) {
      mt += t;
      mv += v;
    }
    mt /= static_cast<double>(pts.size());
    mv /= static_cast<double>(pts.size());
    double stv = 0, stt = 0;
    for (const auto& [t, v] : pts) {
      stv += (t - mt) * (v - mv);
      stt += (t - mt) * (t - mt);
    }
    return stt > 0 ? stv / stt : 0.0;
  }
  std::map<pid_t, Series> series_;
  std::ofstream csv_;
};

// What the nodes logged until the stop: warning lines (all but the simulator's late-frame lines),
// of which liveliness losses ("... is gone ..."), and the largest K of the simulator's "late by
// more than one period (K late frames)" lines.
struct LoggedCounts {
  std::uint64_t warnings = 0, gone = 0, late_frames = 0;
};
LoggedCounts CountLogged(const std::string& log) {
  static const std::regex kLate(R"(late by more than one period \((\d+) late frames\))");
  LoggedCounts c;
  std::istringstream in(log);
  std::smatch m;
  for (std::string line; std::getline(in, line);) {
    if (std::regex_search(line, m, kLate)) {
      c.late_frames = std::max<std::uint64_t>(c.late_frames, std::stoull(m[1].str()));
    } else if (line.find(" warning ") != std::string::npos) {
      ++c.warnings;
      if (line.find(" is gone ") != std::string::npos) ++c.gone;
    }
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bounded soak run of the distributed nodes: memory, missed frames, latency"};
  std::string config_file, bin_dir, work_dir = "/tmp/brids_soak";
  std::uint32_t agents = 30, domain = 231;
  double seconds = 600, rate = 50, decision_hz = 0, episode_s = 20, warmup = 30, sample_s = 5;
  std::vector<std::string> extra;
  app.add_option("--config", config_file, "deployment config (REAL_TIME)")->required();
  app.add_option("--seconds", seconds, "length of the run, warm-up included")
      ->check(CLI::Range(5.0, 86400.0));
  app.add_option("--agents", agents, "learners (one robot each)")->check(CLI::Range(1, 99));
  app.add_option("--rate", rate, "simulator frames (poses) per second")
      ->check(CLI::Range(0.1, 1000.0));
  app.add_option("--decision-hz", decision_hz, "agent decisions per second (default: --rate)")
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--episode-s", episode_s, "episode length cap (frames = rate x this)")
      ->check(CLI::Range(1.0, 3600.0));
  app.add_option("--warmup", warmup, "seconds before the start RSS; at most a quarter of the run");
  app.add_option("--sample-s", sample_s, "RSS sampling period")->check(CLI::Range(0.1, 600.0));
  // Soak runs own domain ids 230..239; runtime.domain_id stops at 232 (Cyclone's ports are
  // 7400 + 250 x domain: above 232 they pass 65535).
  app.add_option("--domain", domain, "DDS domain id: 230 (smoke test), 231, 232")
      ->check(CLI::Range(230, 232));
  app.add_option("--bin-dir", bin_dir, "where brids_launch is (default: this program's dir)");
  app.add_option("--work-dir", work_dir, "working directory of the run (log, out/)");
  app.add_option("--set", extra, "more config overrides (dotted.path=value)");
  brids::config::SetHelpFooter(
      app,
      "brids_soak --config deploy/config/sim_realtime.pbtxt --seconds 600 --agents 30\n"
      "brids_soak --config deploy/config/sim_realtime.pbtxt --seconds 20 --agents 3 --domain 230",
      "0 the run completed and the report is printed; 1 the run failed (no frames, launcher "
      "exited early); 2 bad command line or config.",
      "./brids soak builds the programs and runs this with the shipped real-time config.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  if (bin_dir.empty()) bin_dir = fs::read_symlink("/proc/self/exe").parent_path().string();
  if (decision_hz <= 0) decision_hz = rate;
  warmup = std::clamp(warmup, 0.0, seconds / 4);
  const auto frames_per_episode = static_cast<std::uint32_t>(std::lround(rate * episode_s));

  std::vector<std::string> overrides{
      "runtime.domain_id=" + std::to_string(domain),
      "runtime.mode=REAL_TIME",
      "runtime.auto_start=true",
      "runtime.observers=1",
      "runtime.frame_period_s=" + std::to_string(1.0 / rate),
      "runtime.decision_period_s=" + std::to_string(1.0 / decision_hz),
      "runtime.episode_timeout_s=" + std::to_string(episode_s),
      "episode.agents=" + std::to_string(agents),
      "episode.iterations=" + std::to_string(frames_per_episode),
      "episode.episodes=1000000",  // back to back until the run is stopped
      "run.out_dir=out"};
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  std::optional<brids::config::LoadedConfig> cfg;
  try {
    cfg = brids::config::LoadConfig(config_file, overrides);
  } catch (const brids::config::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  brids::dds::Domain dds_domain(domain, brids::dds::CycloneXml(cfg->config.runtime().network()));
  brids::dds::Participant participant(dds_domain, "soak-observer");
  Observer bus(participant, 1.0 / rate);

  fs::create_directories(work_dir);
  const fs::path log = fs::path(work_dir) / "launch.log";
  fs::remove(log);
  const auto load_start = brids::procfs::LoadAverage();
  const auto start = Clock::now();
  brids::lockstep::Process run(brids::lockstep::CommandLine(fs::path(bin_dir) / "brids_launch",
                                                            fs::absolute(config_file), overrides),
                               log, work_dir);

  MemoryLog memory(fs::path(work_dir) / "rss.csv");
  double load_sum = 0;
  std::size_t load_samples = 0;
  const auto end =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  auto next_sample = start;
  std::optional<int> exited;
  while (Clock::now() < end && !exited) {
    const auto now = Clock::now();
    if (now >= next_sample) {
      memory.Sample(run.pid(), std::chrono::duration<double>(now - start).count());
      load_sum += brids::procfs::LoadAverage()[0];
      ++load_samples;
      next_sample +=
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(sample_s));
    }
    bus.Poll(std::min({next_sample, end, brids::dds::In(100ms)}));
    exited = run.Wait(brids::dds::In(0ms));
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  memory.Sample(run.pid(), elapsed);
  const auto load_end = brids::procfs::LoadAverage();
  const std::string launch_log = run.Log();  // the run's lines, not those of the shutdown
  const int stopped = exited ? brids::lockstep::ExitCode(exited) : run.Stop(brids::dds::In(30s));
  for (const auto until = brids::dds::In(1s); Clock::now() < until;) bus.Poll(until);
  if (exited)
    std::fprintf(stderr, "brids_launch exited early (%d); see %s\n", stopped, log.c_str());
  if (bus.frames == 0) {
    std::fprintf(stderr, "no frames observed; see %s\n", log.c_str());
    return 1;
  }

  // One table (markdown, as it goes into the README), then the same as `SOAK key=value` lines.
  const LoggedCounts logged = CountLogged(launch_log);
  const auto kinds = memory.Summary(warmup);
  const double load_mean = load_samples ? load_sum / static_cast<double>(load_samples) : 0.0;
  const long cores = sysconf(_SC_NPROCESSORS_ONLN);
  fmt::print(
      "soak: {} agents ({} poses a frame) at {:g} Hz, decisions at {:g} Hz, {:.0f} s "
      "(warm-up {:g} s), domain {}\n\n",
      agents, agents + 1, rate, decision_hz, elapsed, warmup, domain);
  fmt::print("| figure | value |\n|---|---|\n");
  for (const auto& k : kinds) {
    fmt::print(
        "| RSS {} ({} process{}{}) | start {:.1f} MiB, end {:.1f} MiB, growth {:+.2f} MiB, "
        "slope {:+.2f} MiB/h{} ({} samples) |\n",
        k.kind, k.processes, k.processes > 1 ? "es" : "", k.processes > 1 ? ", mean" : "",
        k.start_mib, k.end_mib, k.growth_mib, k.slope_mib_h,
        k.processes > 1 ? fmt::format(" (largest {:+.2f} MiB/h)", k.max_slope_mib_h) : "",
        k.samples);
  }
  struct Row {
    const char* name;
    const char* key;
    Distribution* d;
  };
  const Row rows[] = {{"pose publish -> observer", "pose_latency", &bus.pose_latency},
                      {"pose -> action", "action_latency", &bus.action_latency},
                      {"frame interval, simulator stamps", "frame_interval", &bus.frame_interval}};
  for (const auto& r : rows) {
    fmt::print("| {} (ms, n = {}) | p50 {:.3f}, p90 {:.3f}, p99 {:.3f}, max {:.3f} |\n", r.name,
               r.d->count(), r.d->Quantile(0.5), r.d->Quantile(0.9), r.d->Quantile(0.99),
               r.d->Quantile(1.0));
  }
  fmt::print("| frames observed | {} ({:.1f}/s) |\n", bus.frames,
             static_cast<double>(bus.frames) / elapsed);
  fmt::print("| frames missed (sequence gaps at the observer) | {} |\n", bus.frame_gaps);
  fmt::print("| frames late (interval > 1.5 periods) / simulator-logged late | {} / {} |\n",
             bus.late_frames, logged.late_frames);
  fmt::print("| poses observed / missed (per-entity sequence gaps) | {} / {} |\n", bus.poses,
             bus.pose_gaps);
  fmt::print("| actions matched to their frame / unmatched / agents acting | {} / {} / {} |\n",
             bus.actions, bus.unmatched_actions, bus.acting.size());
  fmt::print("| episodes started / completed (records) / final frames | {} / {} / {} |\n",
             bus.started.size(), bus.recorded.size(), bus.final_frames);
  fmt::print("| load average (1 min): start, mean, end ({} cores) | {:.2f}, {:.2f}, {:.2f} |\n",
             cores, load_start[0], load_mean, load_end[0]);
  fmt::print(
      "| node warnings logged (late-frame lines aside) / of them liveliness lost | {} / {} |\n",
      logged.warnings, logged.gone);
  fmt::print("| launcher | {} (exit {}) |\n\n", exited ? "exited early" : "stopped at the end",
             stopped);

  fmt::print(
      "SOAK agents={} poses_per_frame={} rate_hz={:g} decision_hz={:g} seconds={:.1f} "
      "warmup_s={:g} domain={}\n",
      agents, agents + 1, rate, decision_hz, elapsed, warmup, domain);
  for (const auto& k : kinds) {
    fmt::print(
        "SOAK node={} processes={} samples={} rss_start_mib={:.2f} rss_end_mib={:.2f} "
        "growth_mib={:.3f} slope_mib_per_h={:.3f} max_growth_mib={:.3f} "
        "max_slope_mib_per_h={:.3f}\n",
        k.kind, k.processes, k.samples, k.start_mib, k.end_mib, k.growth_mib, k.slope_mib_h,
        k.max_growth_mib, k.max_slope_mib_h);
  }
  for (const auto& r : rows) {
    fmt::print(
        "SOAK {0}_count={1} {0}_p50_ms={2:.3f} {0}_p90_ms={3:.3f} {0}_p99_ms={4:.3f} "
        "{0}_max_ms={5:.3f}\n",
        r.key, r.d->count(), r.d->Quantile(0.5), r.d->Quantile(0.9), r.d->Quantile(0.99),
        r.d->Quantile(1.0));
  }
  fmt::print(
      "SOAK frames={} frames_missed={} frames_late={} sim_logged_late={} poses={} "
      "poses_missed={} actions={} actions_unmatched={} agents_acting={} warnings={} "
      "liveliness_lost={}\n",
      bus.frames, bus.frame_gaps, bus.late_frames, logged.late_frames, bus.poses, bus.pose_gaps,
      bus.actions, bus.unmatched_actions, bus.acting.size(), logged.warnings, logged.gone);
  fmt::print(
      "SOAK episodes_started={} episodes={} final_frames={} load_start={:.2f} load_mean={:.2f} "
      "load_end={:.2f} cores={} launcher_exit={} exited_early={}\n",
      bus.started.size(), bus.recorded.size(), bus.final_frames, load_start[0], load_mean,
      load_end[0], cores, stopped, exited ? 1 : 0);
  std::fflush(stdout);
  return exited ? 1 : 0;
}
