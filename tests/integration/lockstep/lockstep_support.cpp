#include "tests/integration/lockstep/lockstep_support.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "deploy/runner/episode_runner.hpp"
#include "idl/core/file_bytes.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"

extern char** environ;

namespace brids::lockstep {

using namespace std::chrono_literals;

Process::Process(std::vector<std::string> argv, const std::filesystem::path& log_file,
                 const std::filesystem::path& cwd)
    : log_(log_file) {
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  if (posix_spawnp(&pid_, args[0], &actions, nullptr, args.data(), environ) != 0) pid_ = -1;
  posix_spawn_file_actions_destroy(&actions);
  if (pid_ <= 0) throw std::runtime_error("cannot start " + argv.front());
}

Process::~Process() {
  if (pid_ > 0 && !status_ && Stop(dds::In(10s)) == -1) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
}

std::optional<int> Process::Wait(dds::Deadline deadline) {
  while (!status_) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      status_ = status;
      break;
    }
    if (dds::Clock::now() >= deadline) break;
    std::this_thread::sleep_for(5ms);
  }
  return status_;
}

int Process::Stop(dds::Deadline deadline) {
  if (!status_) kill(pid_, SIGTERM);
  return ExitCode(Wait(deadline));
}

std::string Process::Log() const { return ReadFile(log_); }

std::vector<std::string> CommandLine(const std::filesystem::path& program,
                                     const std::filesystem::path& config,
                                     const std::vector<std::string>& overrides,
                                     const std::vector<std::string>& extra) {
  std::vector<std::string> argv{program.string(), "--config", config.string()};
  for (const auto& o : overrides) argv.insert(argv.end(), {"--set", o});
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

std::vector<std::string> NodeArgv(const std::string& program, const std::filesystem::path& config,
                                  const std::vector<std::string>& overrides,
                                  const std::vector<std::string>& extra) {
  return CommandLine(std::filesystem::path(BRIDS_BINARY_DIR) / "bin" / program, config, overrides,
                     extra);
}

std::string ReadFile(const std::filesystem::path& path) { return ReadFileBytes(path).value_or(""); }

bool Process::WaitForLog(const std::string& text, dds::Deadline deadline) const {
  return dds::internal::PollUntil([&] { return Log().find(text) != std::string::npos; }, deadline,
                                  10ms);
}

int ExitCode(const std::optional<int>& status) {
  if (!status) return -1;
  if (WIFEXITED(*status)) return WEXITSTATUS(*status);
  if (WIFSIGNALED(*status)) return 128 + WTERMSIG(*status);
  return -1;
}

std::size_t Count(const std::string& log, const std::string& text) {
  std::size_t n = 0;
  for (auto at = log.find(text); at != std::string::npos; at = log.find(text, at + text.size())) {
    ++n;
  }
  return n;
}

pid_t StartedPid(const std::string& log, const std::string& label, int nth) {
  const std::string line = " " + label + ": started (pid ";
  int seen = 0;
  for (auto at = log.find(line); at != std::string::npos; at = log.find(line, at + 1)) {
    if (++seen == nth) return static_cast<pid_t>(std::stol(log.substr(at + line.size())));
  }
  return 0;
}

bool WaitForAction(dds::Reader<wire::Action>& actions, std::int32_t agent, std::uint32_t episode,
                   std::uint32_t frame, dds::Deadline deadline) {
  return dds::internal::PollUntil(
      [&] {
        for (const auto& s : actions.Take()) {
          const wire::Action& a = s.data;
          if (s.info.valid && a.agent_id == agent && a.episode == episode && a.frame >= frame) {
            return true;
          }
        }
        return false;
      },
      deadline, std::chrono::milliseconds(1));
}

std::vector<std::string> StandInRunOverrides(int domain, int episodes,
                                             const std::filesystem::path& out,
                                             const std::vector<std::string>& more) {
  std::vector<std::string> o{"runtime.domain_id=" + std::to_string(domain),
                             "runtime.mode=REAL_TIME",
                             "runtime.auto_start=true",
                             "runtime.decision_period_s=0.05",
                             "episode.episodes=" + std::to_string(episodes),
                             "episode.iterations=1000",
                             "episode.end_on_arrival=false",
                             "run.out_dir=\"" + out.string() + "\""};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

wire::Pose StandInPose(int entity, std::uint32_t episode, std::uint32_t frame) {
  wire::Pose p;
  p.entity_id = entity;
  p.kind = entity == wire::kInsectEntityId ? wire::EntityKind::kInsect : wire::EntityKind::kRobot;
  p.x_mm = entity == wire::kInsectEntityId ? 700.0 : 400.0 + 150.0 * entity;
  p.y_mm = entity == wire::kInsectEntityId ? 600.0 : 400.0;
  p.episode = episode;
  p.frame = frame;
  p.stamp_ns = dds::StampNowNs();
  p.source = wire::PoseSource::kTracker;
  return p;
}

std::filesystem::path TestDir(const std::string& name) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test-out" / "lockstep" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void Collected::Add(const wire::MergedQTable& table) {
  if (table.target_agent_id != wire::kSharedMergeTarget) {
    merged[{table.target_agent_id, table.episode}] = table;
    return;
  }
  for (std::int32_t id : table.source_ids) merged[{id, table.episode}] = table;
}

bool Collected::Complete(std::uint32_t episodes, std::uint32_t agents) const {
  for (std::uint32_t e = 1; e <= episodes; ++e) {
    if (records.count(e) == 0) return false;
  }
  for (std::uint32_t a = 1; a <= agents; ++a) {
    if (merged.count({static_cast<std::int32_t>(a), episodes}) == 0) return false;
  }
  return true;
}

namespace {

std::string Hex(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

double Num(std::istream& in) {
  std::string token;
  in >> token;
  return std::strtod(token.c_str(), nullptr);
}

template <typename T>
T Int(std::istream& in) {
  long long v = 0;
  in >> v;
  return static_cast<T>(v);
}

}  // namespace

std::string Serialize(const Collected& c) {
  std::ostringstream out;
  for (const auto& [episode, r] : c.records) {
    out << "record " << r.episode << ' ' << (r.arrived ? 1 : 0) << ' ' << r.arrival_frame << ' '
        << r.iterations << ' ' << Hex(r.mean_insect_goal_distance_mm) << ' ' << r.seed << ' '
        << r.strategy << ' ' << r.scores.size();
    for (const auto& s : r.scores)
      out << ' ' << s.agent_id << ' ' << Hex(s.score) << ' ' << Hex(s.weight);
    out << ' ' << r.live_agent_ids.size();
    for (auto id : r.live_agent_ids) out << ' ' << id;
    out << '\n';
  }
  for (const auto& [key, m] : c.merged) {
    out << "merged " << m.target_agent_id << ' ' << m.episode << ' ' << m.strategy << ' '
        << m.n_states << ' ' << m.n_actions << ' ' << m.source_ids.size();
    for (std::size_t i = 0; i < m.source_ids.size(); ++i) {
      out << ' ' << m.source_ids[i] << ' ' << Hex(m.weights.at(i));
    }
    out << ' ' << m.values.size();
    for (double v : m.values) out << ' ' << Hex(v);
    out << '\n';
  }
  return out.str();
}

Collected Deserialize(const std::string& text) {
  Collected c;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    if (kind == "record") {
      wire::EpisodeRecord r;
      r.episode = Int<std::uint32_t>(in);
      r.arrived = Int<int>(in) != 0;
      r.arrival_frame = Int<std::uint32_t>(in);
      r.iterations = Int<std::uint32_t>(in);
      r.mean_insect_goal_distance_mm = Num(in);
      in >> r.seed >> r.strategy;
      const auto n = Int<std::size_t>(in);
      for (std::size_t i = 0; i < n; ++i) {
        wire::AgentScore s;
        s.agent_id = Int<std::int32_t>(in);
        s.score = Num(in);
        s.weight = Num(in);
        r.scores.push_back(s);
      }
      const auto live = Int<std::size_t>(in);
      for (std::size_t i = 0; i < live; ++i) r.live_agent_ids.push_back(Int<std::int32_t>(in));
      c.records[r.episode] = r;
    } else if (kind == "merged") {
      wire::MergedQTable m;
      m.target_agent_id = Int<std::int32_t>(in);
      m.episode = Int<std::uint32_t>(in);
      in >> m.strategy;
      m.n_states = Int<std::uint32_t>(in);
      m.n_actions = Int<std::uint32_t>(in);
      const auto sources = Int<std::size_t>(in);
      for (std::size_t i = 0; i < sources; ++i) {
        m.source_ids.push_back(Int<std::int32_t>(in));
        m.weights.push_back(Num(in));
      }
      const auto n = Int<std::size_t>(in);
      m.values.reserve(n);
      for (std::size_t i = 0; i < n; ++i) m.values.push_back(Num(in));
      c.Add(m);
    }
  }
  return c;
}

dds::QosOptions ObserverQos(std::int32_t history_depth) {
  dds::QosOptions o;
  o.history_depth = history_depth;
  o.liveliness_lease = std::chrono::seconds(3600);  // runtime.liveliness_lease_s's maximum
  return o;
}

Collector::Collector(const dds::Participant& participant)
    : records_(participant, dds::kEpisodeRecordTopic, ObserverQos(1000)),
      merged_(participant, dds::kMergedQTableTopic, ObserverQos(1000)) {}

void Collector::Poll() {
  for (auto& s : records_.Take()) {
    if (s.info.valid) collected_.records[s.data.episode] = s.data;
  }
  for (auto& s : merged_.Take()) {
    if (s.info.valid) collected_.Add(s.data);
  }
}

bool Collector::WaitComplete(std::uint32_t episodes, std::uint32_t agents, dds::Deadline deadline) {
  return dds::internal::PollUntil(
      [&] {
        Poll();
        return collected_.Complete(episodes, agents);
      },
      deadline, 5ms);
}

std::string CompareWithInProcess(const Collected& got, const std::filesystem::path& config_file,
                                 const std::vector<std::string>& overrides) {
  const config::LoadedConfig cfg = config::LoadConfig(config_file, overrides);
  deploy::InProcessRun run(cfg);
  const deploy::RunResult want = run.Run();
  std::ostringstream diff;
  int differences = 0;
  auto differ = [&](const std::string& what) {
    if (++differences <= 10) diff << what << '\n';
  };
  for (const auto& e : want.episodes) {
    const auto it = got.records.find(e.episode);
    if (it == got.records.end()) {
      differ("episode " + std::to_string(e.episode) + ": no record");
      continue;
    }
    const wire::EpisodeRecord& r = it->second;
    const std::string ep = "episode " + std::to_string(e.episode) + ": ";
    if (r.arrived != e.arrival_iteration.has_value() ||
        (r.arrived && r.arrival_frame != *e.arrival_iteration)) {
      differ(ep + "arrival " + (r.arrived ? std::to_string(r.arrival_frame) : "none") +
             " != in-process " +
             (e.arrival_iteration ? std::to_string(*e.arrival_iteration) : "none"));
    }
    if (r.iterations != e.iterations) differ(ep + "iterations differ");
    if (r.mean_insect_goal_distance_mm != e.mean_goal_distance_mm) {
      differ(ep + "mean distance " + Hex(r.mean_insect_goal_distance_mm) + " != in-process " +
             Hex(e.mean_goal_distance_mm));
    }
    if (r.seed != e.seed) differ(ep + "seed differs");
    if (r.strategy != e.strategy) differ(ep + "strategy differs");
    if (r.scores.size() != e.agents.size()) {
      differ(ep + "number of agents differs");
      continue;
    }
    for (std::size_t i = 0; i < e.agents.size(); ++i) {
      const auto& a = e.agents[i];
      const auto& s = r.scores[i];
      const std::string ag = ep + "agent " + std::to_string(a.agent_id) + ": ";
      if (s.agent_id != static_cast<std::int32_t>(a.agent_id)) differ(ag + "id differs");
      if (s.score != a.score) differ(ag + "score " + Hex(s.score) + " != " + Hex(a.score));
      if (s.weight != a.weight) differ(ag + "weight " + Hex(s.weight) + " != " + Hex(a.weight));
    }
  }
  if (got.records.size() != want.episodes.size()) differ("extra episode records");
  const auto last = static_cast<std::uint32_t>(want.episodes.size());
  for (std::size_t i = 0; i < want.final_tables.size(); ++i) {
    const auto target = static_cast<std::int32_t>(i + 1);
    const auto it = got.merged.find({target, last});
    const std::string ag = "final table of agent " + std::to_string(target) + ": ";
    if (it == got.merged.end()) {
      differ(ag + "no merged table of episode " + std::to_string(last));
      continue;
    }
    const auto& values = want.final_tables[i].values();
    const auto& m = it->second;
    if (m.values.size() != static_cast<std::size_t>(values.size())) {
      differ(ag + "size differs");
      continue;
    }
    std::size_t unequal = 0;
    for (std::size_t k = 0; k < m.values.size(); ++k) {
      unequal += m.values[k] != values.data()[k] ? 1 : 0;
    }
    if (unequal != 0) differ(ag + std::to_string(unequal) + " values differ");
  }
  return diff.str();
}

LaunchedRun RunLaunched(const std::filesystem::path& config,
                        const std::vector<std::string>& overrides,
                        const std::filesystem::path& dir, std::uint32_t episodes,
                        std::uint32_t agents, std::chrono::seconds timeout) {
  const config::LoadedConfig cfg = config::LoadConfig(config, overrides);
  dds::Domain domain(cfg.config.runtime().domain_id(),
                     dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "lockstep-test");
  Collector collector(participant);
  Process launch(NodeArgv("brids_launch", config, overrides), dir / "launch.log", dir);
  LaunchedRun run;
  run.complete = collector.WaitComplete(episodes, agents, dds::In(timeout));
  if (run.complete) run.exit_code = ExitCode(launch.Wait(dds::In(std::chrono::seconds(30))));
  run.collected = collector.collected();
  run.log = launch.Log();
  return run;
}

}  // namespace brids::lockstep
