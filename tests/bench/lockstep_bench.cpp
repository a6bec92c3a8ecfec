// brids_lockstep_bench: the lockstep frame rate and the episode merge time of a distributed
// run (brids_launch: simulator + N agents + coordinator on this machine, loopback), seen from
// an observing participant. Not a test: run it through tests/bench/lockstep_bench.sh.
//
//   brids_lockstep_bench --config deploy/config/sim_local.pbtxt --agents 10 [--iterations 500]
//                        [--episodes 3] [--domain 40] [--bin-dir DIR] [--work-dir DIR]
//                        [--set dotted.path=value ...] [--machine NETNS:ADDRESS:ONLY ...]
//                        [--agents-per-process K] [--delivery waitset|listener]
//                        [--shared-memory] [--deadline-s S]
//
// The layout: --agents-per-process K (0, the default: the config's launch list, one learner a
// process in sim_local) hosts the learners K per brids_agent process (launch entries agent_ids
// "1-K", "K+1-2K", ...; each learner still its own participant); --delivery sets
// runtime.delivery (listener: the agents decide and the simulator steps in Cyclone's
// on_data_available; default: the config's). Both are printed with the figures.
// --shared-memory sets runtime.network.shared_memory (iceoryx: brids_launch starts and stops
// RouDi; idl/dds/shared_memory.hpp); this observer stays on UDP (it exists before RouDi does),
// printed as shared_memory=1. --deadline-s: give up on a run that has not completed (600 s).
//
// The observer reads brids/frame_sampled, as the coordinator does (idl/dds/frame_writer.hpp): each
// episode's first and final frames and about one every 10 ms, so it costs the frame's writer no
// datagram a frame. Per episode: frame rate = the final frame's number / (receipt of the final
// frame - receipt of frame 0, both stamped on the observer's receive thread); merge time = receipt
// of the episode's last brids/episode_stats -> receipt of the brids/qtable_merged sample that
// completes every agent's merged table (the one shared sample, or the last of the per-agent ones),
// both stamped on the receive thread too (MergeStamps). The observer takes the highest participant
// index discovery reaches, so every writer serves it after the nodes: its receipts are no earlier
// than theirs. Memory: the peak resident set (VmHWM) of every node process (the launcher's
// children), sampled every 100 ms while the run lasts. Prints one line of key=value figures
// (medians over episodes; memory in KiB, the largest agent and each other node). frame_median_us:
// the median over consecutive sampled frames of an episode of (interval between their receipts /
// frames between them), stamped by a topic filter on the observer's receive thread, which hands
// only frame 0 and the final frames to the observer's loop: the median period of ~10 ms windows,
// the figure to hold against ddsperf's median round trip, the period (a mean) against its mean.
// wakeups_per_frame, cpu_us_per_frame: from frame 0 of episode 2 to the last final frame (the
// frames stepped between, by their numbers), the voluntary context switches (a thread blocked, then
// woken) and CPU time of every thread of every node process and of this observer, per frame
// (/proc/<pid>/task/*: status, schedstat): what the levers change, nearly independent of the
// machine's other load (merges between episodes are included: a few dozen wake-ups each). start_s:
// from starting the launcher(s) to frame 0 of episode 1 (every participant discovered and matched,
// the coordinator's START through). --count-command CMD (tests/bench/netns_bench.sh): a shell
// command printing integers (counters: packets, bytes); run at the same two points as the wake-up
// count, it gives count_per_frame = the first one's increase / the frames stepped in between
// (steady-state frames, start-up discovery excluded) and count_deltas = every one's increase
// (comma-separated). --machine (repeatable; root): instead of one brids_launch on this host, one
// per network namespace NETNS, run as `ip netns exec NETNS brids_launch ... --set
// runtime.network.interface=ADDRESS --only ONLY` (tests/bench/netns_bench.sh sets them up; this
// program then runs in the first machine's namespace).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <tuple>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"
#include "tests/bench/task_usage.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"
#include "tests/procfs/procfs.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using brids::dds::Clock;

struct EpisodeTimes {
  std::optional<Clock::time_point> first_frame, final_frame;
  std::uint32_t final_number = 0;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The integers the shell command 'command' prints (none when it fails).
std::vector<long long> CountOf(const std::string& command) {
  if (command.empty()) return {};
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {};
  std::vector<long long> n;
  long long v = 0;
  while (std::fscanf(pipe, "%lld", &v) == 1) n.push_back(v);
  return pclose(pipe) == 0 ? n : std::vector<long long>{};
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Stamps every brids/frame sample as Cyclone's receive thread delivers it; passes on only an
// episode's first and final frames.
struct FrameStamps {
  std::mutex mutex;
  std::vector<std::tuple<std::uint32_t, std::uint32_t, Clock::time_point>> at;  // episode, frame
  static bool Screen(const void* sample, void* arg) {
    const auto* f = static_cast<const brids_wire_Frame*>(sample);
    auto* self = static_cast<FrameStamps*>(arg);
    {
      std::lock_guard lock(self->mutex);
      self->at.emplace_back(f->episode, f->number, Clock::now());
    }
    return f->number == 0 || f->terminated || f->truncated;
  }
  // When frame 0 and frame 'last' of 'episode' came in (the last receipt of each: a frame
  // published again is stamped again), if both did.
  std::optional<std::pair<Clock::time_point, Clock::time_point>> Span(std::uint32_t episode,
                                                                      std::uint32_t last) {
    std::lock_guard lock(mutex);
    std::optional<Clock::time_point> first, final;
    for (const auto& [e, n, t] : at) {
      if (e != episode) continue;
      if (n == 0 && !final) first = t;
      if (n == last) final = t;
    }
    if (!first || !final) return std::nullopt;
    return std::pair{*first, *final};
  }
  // The median over consecutive sampled frames of an episode of (interval / frames between).
  double MedianIntervalUs() {
    std::lock_guard lock(mutex);
    std::vector<double> d;
    for (std::size_t i = 1; i < at.size(); ++i) {
      const auto& [e0, n0, t0] = at[i - 1];
      const auto& [e1, n1, t1] = at[i];
      if (e0 == e1 && n1 > n0)
        d.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / (n1 - n0));
    }
    return Median(d);
  }
};

// The merge's two ends, stamped on the observer's receive thread as the frames are: the
// receipt of an episode's agents-th brids/episode_stats sample, and of the brids/qtable_merged
// sample that completes every agent's merged table (the one shared sample, or the last of the
// per-agent ones). Stamped by the main loop instead, they carried its wake-up: with the
// observer served last and the next episode's frames on both cores, 40-50 ms at 30 agents
// while the agents had their tables and the next episode ran (tests/bench/README.md).
struct MergeStamps {
  std::mutex mutex;
  std::uint32_t agents = 0;
  std::map<std::uint32_t, std::uint32_t> stats, merged;  // per episode
  std::map<std::uint32_t, Clock::time_point> last_stats, last_merged;
  static bool Stats(const void* sample, void* arg) {
    const auto* s = static_cast<const brids_wire_EpisodeStats*>(sample);
    auto* self = static_cast<MergeStamps*>(arg);
    std::lock_guard lock(self->mutex);
    if (++self->stats[s->episode] == self->agents) self->last_stats[s->episode] = Clock::now();
    return true;
  }
  static bool Merged(const void* sample, void* arg) {
    const auto* m = static_cast<const brids_wire_MergedQTable*>(sample);
    auto* self = static_cast<MergeStamps*>(arg);
    std::lock_guard lock(self->mutex);
    const bool shared = m->target_agent_id == brids::wire::kSharedMergeTarget;
    auto& n = self->merged[m->episode];
    n += shared ? m->source_ids._length : 1;
    if (n >= self->agents && self->last_merged.count(m->episode) == 0) {
      self->last_merged[m->episode] = Clock::now();
    }
    return true;
  }
  // Every agent's merged table of 'episode' is in.
  bool Complete(std::uint32_t episode) {
    std::lock_guard lock(mutex);
    return last_merged.count(episode) > 0;
  }
  // Receipt of the last statistics -> of the last merged table, per episode that has both.
  std::vector<double> Seconds() {
    std::lock_guard lock(mutex);
    std::vector<double> out;
    for (const auto& [episode, from] : last_stats) {
      const auto to = last_merged.find(episode);
      if (episode > 0 && to != last_merged.end() && to->second >= from) {
        out.push_back(std::chrono::duration<double>(to->second - from).count());
      }
    }
    return out;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lockstep frame rate and merge time of a distributed run"};
  std::string config_file, bin_dir, work_dir = "/tmp/brids_lockstep_bench", count_command;
  std::uint32_t agents = 3, iterations = 500, episodes = 3, domain = 40;
  std::vector<std::string> extra, machines;
  app.add_option("--config", config_file, "deployment config")->required();
  app.add_option("--agents", agents, "learners");
  app.add_option("--iterations", iterations, "iterations per episode");
  app.add_option("--episodes", episodes, "episodes");
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--bin-dir", bin_dir, "where brids_launch is (default: this program's dir)");
  app.add_option("--work-dir", work_dir, "working directory of the run (logs)");
  app.add_option("--set", extra, "more config overrides (dotted.path=value)");
  app.add_option("--count-command", count_command,
                 "shell command printing a counter (packets); gives count_per_frame");
  app.add_option("--machine", machines, "NETNS:ADDRESS:ONLY, one launcher per namespace (root)");
  std::uint32_t per_process = 0;
  std::string delivery;  // "": the config's runtime.delivery
  app.add_option("--agents-per-process", per_process,
                 "learners per brids_agent process (0: the config's launch list)")
      ->check(CLI::Range(0, 1000));
  app.add_option("--delivery", delivery, "runtime.delivery: waitset or listener (default: the config's)")
      ->check(CLI::IsMember({"waitset", "listener"}));
  bool shared_memory = false;
  app.add_flag("--shared-memory", shared_memory,
               "runtime.network.shared_memory=true (brids_launch starts iceoryx's RouDi)");
  int deadline_s = 600;
  app.add_option("--deadline-s", deadline_s, "give up on a run not complete by then")
      ->check(CLI::Range(1, 3600));
  CLI11_PARSE(app, argc, argv);
  if (bin_dir.empty()) bin_dir = fs::read_symlink("/proc/self/exe").parent_path().string();

  std::vector<std::string> overrides{"runtime.domain_id=" + std::to_string(domain),
                                     "episode.agents=" + std::to_string(agents),
                                     "episode.iterations=" + std::to_string(iterations),
                                     "episode.episodes=" + std::to_string(episodes)};
  if (!delivery.empty()) {
    overrides.push_back(std::string("runtime.delivery=") +
                        (delivery == "listener" ? "LISTENER" : "WAITSET"));
  }
  if (per_process > 0) {
    std::string nodes = "runtime.launch.node={kind: \"simulator\" essential: true}";
    for (std::uint32_t first = 1; first <= agents; first += per_process) {
      const std::uint32_t last = std::min(agents, first + per_process - 1);
      nodes += ",{kind: \"agent\" agent_ids: \"" + std::to_string(first) + "-" +
               std::to_string(last) + "\"}";
    }
    overrides.push_back(nodes + ",{kind: \"coordinator\" essential: true exit_ends_run: true}");
  }
  if (shared_memory) overrides.emplace_back("runtime.network.shared_memory=true");
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  brids::config::LoadedConfig cfg;
  try {
    cfg = brids::config::LoadConfig(config_file, overrides);
  } catch (const brids::config::ConfigError& e) {
    std::fprintf(stderr, "brids_lockstep_bench: %s\n", e.what());
    return 2;
  }
  // The observer on UDP: with shared memory its iceoryx runtime would wait for a RouDi that the
  // launcher starts only later.
  brids::config::Config observer_config = cfg.config;
  observer_config.mutable_runtime()->mutable_network()->set_shared_memory(false);
  // The highest participant index of the plan: the simulator sends each frame to its readers in
  // index order, so the observer is served after the agents (and the coordinator) and is not on
  // the chain it measures (deploy/launcher/supervisor.hpp "Start order").
  brids::dds::Domain dds_domain(
      domain, brids::dds::CycloneXml(observer_config, domain, std::nullopt, false,
                                     brids::dds::ParticipantIndex::kHighest));
  brids::dds::Participant participant(dds_domain, "lockstep-bench");
  brids::dds::QosOptions deep;
  deep.history_depth = 1000;
  FrameStamps stamps;
  dds_topic_filter frame_filter{};
  frame_filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
  frame_filter.f.sample_arg = &FrameStamps::Screen;
  frame_filter.arg = &stamps;
  brids::dds::Reader<brids::wire::Frame> frames(participant, brids::dds::kFrameSampledTopic, deep,
                                                &frame_filter);
  MergeStamps merge_stamps;
  merge_stamps.agents = agents;
  dds_topic_filter stats_filter{};
  stats_filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
  stats_filter.f.sample_arg = &MergeStamps::Stats;
  stats_filter.arg = &merge_stamps;
  dds_topic_filter merged_filter = stats_filter;
  merged_filter.f.sample_arg = &MergeStamps::Merged;
  brids::dds::Reader<brids::wire::EpisodeStats> stats(participant, brids::dds::kEpisodeStatsTopic,
                                                      deep, &stats_filter);
  brids::dds::Reader<brids::wire::MergedQTable> merged(participant, brids::dds::kMergedQTableTopic,
                                                       deep, &merged_filter);
  brids::dds::WaitSet waitset(participant);
  waitset.AttachData(frames);
  waitset.AttachData(stats);
  waitset.AttachData(merged);

  fs::create_directories(work_dir);
  const fs::path log = fs::path(work_dir) / ("launch_" + std::to_string(agents) + ".log");
  fs::remove(log);
  const auto launched = Clock::now();
  std::vector<std::unique_ptr<brids::lockstep::Process>> runs;
  const auto launcher = fs::path(bin_dir) / "brids_launch";
  if (machines.empty()) {
    runs.push_back(std::make_unique<brids::lockstep::Process>(
        brids::lockstep::CommandLine(launcher, fs::absolute(config_file), overrides), log,
        work_dir));
  }
  for (std::size_t m = 0; m < machines.size(); ++m) {
    const auto a = machines[m].find(':'), b = machines[m].find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) {
      std::fprintf(stderr, "--machine %s: want NETNS:ADDRESS:ONLY\n", machines[m].c_str());
      return 2;
    }
    auto command = brids::lockstep::CommandLine(
        launcher, fs::absolute(config_file), overrides,
        {"--set", "runtime.network.interface=" + machines[m].substr(a + 1, b - a - 1), "--only",
         machines[m].substr(b + 1)});
    command.insert(command.begin(), {"ip", "netns", "exec", machines[m].substr(0, a)});
    runs.push_back(std::make_unique<brids::lockstep::Process>(
        command,
        fs::path(work_dir) /
            ("launch_" + std::to_string(agents) + "_m" + std::to_string(m + 1) + ".log"),
        work_dir));
  }
  brids::lockstep::Process& run = *runs.front();

  std::map<std::uint32_t, EpisodeTimes> times;
  const auto deadline = brids::dds::In(std::chrono::seconds(deadline_s));
  auto done = [&] {
    const auto it = times.find(episodes);
    // The final frame too: a main loop held up (a slow --count-command) can take the last
    // merged tables in the same pass as the frame 0 before them, the final frame still unread.
    return it != times.end() && merge_stamps.Complete(episodes) && it->second.final_frame;
  };
  std::optional<Clock::time_point> exited;
  std::map<pid_t, std::pair<std::string, long>> peak;  // per node process: kind, max VmHWM
  auto sample_memory = [&] {
    for (const auto& r : runs) {
      for (const pid_t child : brids::procfs::Children(r->pid())) {
        const std::string kind = brids::procfs::NodeKind(child);
        const long kib = brids::procfs::StatusKib(child, "VmHWM");
        if (kind.empty() || kib < 0) continue;
        auto& p = peak[child];
        p.first = kind;
        p.second = std::max(p.second, kib);
      }
    }
  };
  using brids::bench::TaskUsage;
  auto usage = [&] {
    std::vector<pid_t> pids{getpid()};
    for (const auto& r : runs) {
      for (const pid_t child : brids::procfs::Children(r->pid())) pids.push_back(child);
    }
    return brids::bench::UsageOf(pids);
  };
  std::optional<TaskUsage> usage_from, usage_to;
  // --count-command at the same two points, each on its own thread: the command (ip netns exec
  // four times) takes ~0.1 s, which must not hold up this loop's samples.
  std::vector<long long> count_from, count_to;
  std::vector<std::thread> counting;
  auto last_sample = Clock::now() - 1s;
  while (!done() && Clock::now() < deadline) {
    if (Clock::now() - last_sample > 100ms) {
      sample_memory();
      last_sample = Clock::now();
    }
    if (!exited && run.Wait(brids::dds::In(0ms))) exited = Clock::now();
    if (exited && Clock::now() - *exited > 2s) break;  // what it published is in by now
    waitset.Wait(brids::dds::In(100ms));
    const auto now = Clock::now();
    for (const auto& s : frames.Take()) {
      if (!s.info.valid) continue;
      auto& t = times[s.data.episode];
      if (s.data.number == 0 && !t.first_frame) t.first_frame = now;
      if (s.data.number == 0 && s.data.episode == 2 && !usage_from) {
        usage_from.emplace(usage());
        counting.emplace_back([&] { count_from = CountOf(count_command); });
      }
      if (s.data.truncated || s.data.terminated) {
        t.final_frame = now;
        t.final_number = s.data.number;
        if (s.data.episode == episodes && usage_from) {
          usage_to.emplace(usage());
          counting.emplace_back([&] { count_to = CountOf(count_command); });
        }
      }
    }
    stats.Take();  // counted and stamped by MergeStamps, on the receive thread
    merged.Take();
  }
  for (auto& t : counting) t.join();
  if (!done()) {
    std::fprintf(stderr, "run did not complete; see %s\n", log.c_str());
    return 1;
  }
  std::vector<double> rates, merges;
  for (const auto& [episode, t] : times) {
    // The receive thread's stamps: the loop below the filter may take frame 0 and the final
    // frame of a short episode in one go (a period of 0).
    if (const auto span = stamps.Span(episode, t.final_number);
        span && t.final_number > 0 && span->second > span->first) {
      rates.push_back(t.final_number / Seconds(span->second - span->first));
    }
  }
  merges = merge_stamps.Seconds();
  sample_memory();
  const double rate = Median(rates);
  const auto first = times.find(1);
  const double start_s = first != times.end() && first->second.first_frame
                             ? Seconds(*first->second.first_frame - launched)
                             : 0.0;
  std::uint32_t total_frames = 0;
  std::uint32_t measured_frames = 0;  // stepped from frame 0 of episode 2 to the last final one
  for (const auto& [episode, t] : times) {
    total_frames += t.final_number + 1;
    if (episode >= 2) measured_frames += t.final_number + (episode == 2 ? 0 : 1);
  }
  auto per_frame = [&](double TaskUsage::*what) {
    if (!usage_from || !usage_to || measured_frames == 0) return 0.0;
    return (*usage_to.*what - *usage_from.*what) / static_cast<double>(measured_frames);
  };
  std::map<std::string, long> memory;  // node kind -> peak KiB (agents: the largest)
  for (const auto& [pid, p] : peak) memory[p.first] = std::max(memory[p.first], p.second);
  std::string memory_text;
  for (const auto& [kind, kib] : memory)
    memory_text += " rss_" + kind + "_kib=" + std::to_string(kib);
  if (!count_from.empty() && count_to.size() == count_from.size() && measured_frames > 0) {
    const double per =
        static_cast<double>(count_to[0] - count_from[0]) / static_cast<double>(measured_frames);
    memory_text += " count_per_frame=" + std::to_string(per) + " count_deltas=";
    for (std::size_t i = 0; i < count_from.size(); ++i) {
      memory_text += (i > 0 ? "," : "") + std::to_string(count_to[i] - count_from[i]);
    }
  }
  std::printf(
      "agents=%u agents_per_process=%u delivery=%s shared_memory=%d episodes=%zu frames_per_s=%.1f frame_period_us=%.1f frame_median_us=%.1f "
      "merge_ms=%.2f start_s=%.2f frames=%u wakeups_per_frame=%.1f cpu_us_per_frame=%.1f%s\n",
      agents, per_process,
      cfg.config.runtime().delivery() == brids::config::Runtime::LISTENER ? "listener" : "waitset",
      shared_memory ? 1 : 0, rates.size(), rate, rate > 0 ? 1e6 / rate : 0.0, stamps.MedianIntervalUs(),
      Median(merges) * 1e3, start_s, total_frames, per_frame(&TaskUsage::switches),
      per_frame(&TaskUsage::cpu_ns) / 1e3, memory_text.c_str());
  for (auto& r : runs) r->Stop(brids::dds::In(20s));
  return 0;
}
