// Crash tolerance over real processes: an agent killed with SIGKILL mid-episode (the lockstep
// goes on with the survivors, the restarted agent rejoins at the next episode from its
// checkpoint), and the coordinator killed with SIGKILL and restarted (it resumes from its
// checkpoint; every episode is accounted exactly once), and the tracker killed in a real-time
// run (the agents stop acting until its poses return). Domain ids 90..99.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "agents/node/policy_file.hpp"
#include "coordinator/checkpoint.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";

// This process on the run's domain, with the Cyclone XML the nodes generate.
struct Observer {
  explicit Observer(const std::vector<std::string>& overrides)
      : cfg(config::LoadConfig(kConfig, overrides)),
        domain(cfg.config.runtime().domain_id(), dds::CycloneXml(cfg.config.runtime().network())),
        participant(domain, "crash-test"),
        collector(participant) {}
  config::LoadedConfig cfg;
  dds::Domain domain;
  dds::Participant participant;
  Collector collector;
};

// The pid in the launcher's n-th (1-based) "<label>: started (pid N)" line; 0 if not there.
pid_t StartedPid(const std::string& log, const std::string& label, int nth) {
  const std::regex line(label + ": started \\(pid ([0-9]+)\\)");
  int seen = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it) {
    if (++seen == nth) return static_cast<pid_t>(std::stol((*it)[1]));
  }
  return 0;
}

// episodes.csv as (episode, agent) -> number of rows.
std::map<std::pair<int, int>, int> CsvRows(const fs::path& csv) {
  std::map<std::pair<int, int>, int> rows;
  std::istringstream in(ReadFile(csv));
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    if (cells.size() < 9) continue;
    ++rows[{std::stoi(cells[0]), std::stoi(cells[8])}];  // episode, agent_id
  }
  return rows;
}

double Seconds(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Waits for 'text' in the process's log; the time it took from 'since' (-1 s if it never came).
double SecondsUntilLog(const Process& p, const std::string& text, dds::Deadline since) {
  if (!p.WaitForLog(text, dds::In(30s))) return -1;
  return Seconds(dds::Clock::now() - since);
}

// Agent 2 is killed with SIGKILL at frame 50 of episode 2 (of 4). The simulator and the
// coordinator notice through liveliness, episode 2 completes with agents 1 and 3 (named
// absent: agent 2; weights renormalised over 1 and 3), the launcher restarts agent 2, it sits
// the rest of episode 2 out and rejoins at episode 3 from its checkpoint (its table after
// episode 1, which is the merged table it received), and the run completes.
TEST(Crash, AgentKilledMidEpisodeRejoinsFromItsCheckpoint) {
  const auto dir = TestDir("crash_agent");
  const fs::path out = dir / "out";
  const std::vector<std::string> overrides{"runtime.domain_id=90", "episode.iterations=200",
                                           "episode.episodes=4",
                                           "run.out_dir=\"" + out.string() + "\""};
  Observer obs(overrides);
  dds::QosOptions deep;
  deep.history_depth = 64;
  dds::Reader<wire::Action> actions(obs.participant, dds::kActionTopic, deep);
  dds::Reader<wire::QTable> tables(obs.participant, dds::kQTableTopic, deep);
  std::vector<dds::Sample<wire::QTable>> agent2_tables;
  auto take_tables = [&] {
    for (auto& s : tables.Take()) {
      if (s.info.valid && s.data.agent_id == 2) agent2_tables.push_back(s);
    }
  };
  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);

  // Mid-episode: agent 2 has acted on frame 50 of episode 2.
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        take_tables();
        for (const auto& s : actions.Take()) {
          if (s.info.valid && s.data.agent_id == 2 && s.data.episode == 2 && s.data.frame >= 50)
            return true;
        }
        return false;
      },
      dds::In(120s), 1ms))
      << launch.Log();
  const pid_t agent2 = StartedPid(launch.Log(), "agent:2", 1);
  ASSERT_GT(agent2, 0) << launch.Log();
  // Its checkpoint now: the table after episode 1.
  const fs::path checkpoint = out / "policy_agent2.pb";
  agents::PolicyProvenance saved;
  const agents::QTable at_kill = agents::LoadPolicy(checkpoint, 640, 8, &saved);
  EXPECT_EQ(saved.episode, 1u);
  EXPECT_EQ(saved.agent_id, 2);
  std::set<dds_instance_handle_t> old_writers;
  take_tables();
  for (const auto& s : agent2_tables) old_writers.insert(s.info.publication);

  const auto killed = dds::Clock::now();
  ASSERT_EQ(::kill(agent2, SIGKILL), 0);
  const double sim_s = SecondsUntilLog(launch, "agent 2 is gone (its action writer", killed);
  const double coord_s = SecondsUntilLog(launch, "agent 2 is gone (its statistics writer", killed);
  std::printf("agent 2 killed: the simulator noticed after %.2f s, the coordinator after %.2f s\n",
              sim_s, coord_s);
  EXPECT_GE(sim_s, 0) << launch.Log();
  EXPECT_LE(sim_s, 2.0) << launch.Log();
  EXPECT_GE(coord_s, 0) << launch.Log();
  EXPECT_LE(coord_s, 2.0) << launch.Log();

  ASSERT_TRUE(obs.collector.WaitComplete(4, 3, dds::In(120s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  const std::string log = launch.Log();
  EXPECT_GT(StartedPid(log, "agent:2", 2), 0) << "agent 2 was not restarted\n" << log;
  EXPECT_EQ(StartedPid(log, "agent:2", 3), 0) << log;

  // The exact outcome: every episode recorded; agent 2 absent from episode 2 only.
  const auto& records = obs.collector.collected().records;
  ASSERT_EQ(records.size(), 4u);
  for (const auto& [episode, r] : records) {
    const bool crashed = episode == 2;
    EXPECT_EQ(r.absent_agent_ids,
              crashed ? std::vector<std::int32_t>{2} : std::vector<std::int32_t>{})
        << "episode " << episode;
    EXPECT_EQ(r.live_agent_ids,
              crashed ? (std::vector<std::int32_t>{1, 3}) : (std::vector<std::int32_t>{1, 2, 3}))
        << "episode " << episode;
    // score_weighted: w_i = s_i / sum of the live agents' scores.
    double total = 0, weights = 0;
    for (const auto& s : r.scores) total += s.score;
    for (const auto& s : r.scores) {
      EXPECT_NEAR(s.weight, s.score / total, 1e-12)
          << "episode " << episode << " agent " << s.agent_id;
      weights += s.weight;
    }
    EXPECT_NEAR(weights, 1.0, 1e-12) << "episode " << episode;
  }
  // The merged table of episode 2 is a merge of agents 1 and 3 only; none was sent to 2.
  const auto& merged = obs.collector.collected().merged;
  ASSERT_EQ(merged.count({1, 2}), 1u);
  EXPECT_EQ(merged.at({1, 2}).source_ids, (std::vector<std::int32_t>{1, 3}));
  EXPECT_EQ(merged.count({2, 2}), 0u);

  // Statistics counted once per agent per episode (the CSV is the accounting).
  std::map<std::pair<int, int>, int> want;
  for (int e = 1; e <= 4; ++e) {
    for (int a = 1; a <= 3; ++a) {
      if (!(e == 2 && a == 2)) want[{e, a}] = 1;
    }
  }
  EXPECT_EQ(CsvRows(out / "episodes.csv"), want);

  // The restarted process sat episode 2 out (or found it over) and resumed from the
  // checkpoint: the table it published on rejoining equals the checkpoint file exactly, which
  // is the merged table it had received after episode 1.
  EXPECT_EQ(Count(log, "resumed from checkpoint " + checkpoint.string()), 1u) << log;
  take_tables();
  std::optional<wire::QTable> rejoined;
  for (const auto& s : agent2_tables) {
    if (old_writers.count(s.info.publication) == 0 && s.data.episode == 1) rejoined = s.data;
  }
  ASSERT_TRUE(rejoined.has_value()) << log;
  ASSERT_EQ(rejoined->values.size(), static_cast<std::size_t>(at_kill.values().size()));
  for (std::size_t i = 0; i < rejoined->values.size(); ++i) {
    ASSERT_EQ(rejoined->values[i], at_kill.values().data()[i]) << "cell " << i;
  }
  ASSERT_EQ(merged.count({2, 1}), 1u);
  EXPECT_EQ(rejoined->values, merged.at({2, 1}).values);
  EXPECT_EQ(Count(log, "rejected"), 0u) << log;
}

// The coordinator is killed with SIGKILL at frame 50 of episode 3 (of 5) and started again by
// hand with the same command line. It resumes after episode 2 from its checkpoint, collects
// episode 3 from the simulator and agents (which went on), and the run's numbers are exactly
// the in-process run's: each episode accounted once.
TEST(Crash, CoordinatorKilledAndRestartedResumesFromItsCheckpoint) {
  const auto dir = TestDir("crash_coordinator");
  const fs::path out = dir / "out";
  const std::vector<std::string> overrides{"runtime.domain_id=91", "episode.iterations=200",
                                           "episode.episodes=5",
                                           "run.out_dir=\"" + out.string() + "\""};
  Observer obs(overrides);
  dds::Reader<wire::Frame> frames(obs.participant, dds::kFrameTopic);
  auto nodes_argv = NodeArgv("brids_launch", kConfig, overrides, {"--only", "simulator,agent"});
  Process nodes(nodes_argv, dir / "nodes.log", dir);
  const auto coordinator_argv = NodeArgv("brids_coordinator", kConfig, overrides);
  auto first = std::make_unique<Process>(coordinator_argv, dir / "coordinator1.log", dir);
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (const auto& f : frames.Take()) {
          if (f.info.valid && f.data.episode == 3 && f.data.number >= 50) return true;
        }
        return false;
      },
      dds::In(120s), 1ms))
      << first->Log() << nodes.Log();
  ASSERT_EQ(::kill(first->pid(), SIGKILL), 0);
  EXPECT_EQ(ExitCode(first->Wait(dds::In(10s))), 128 + SIGKILL);
  const std::string first_log = first->Log();
  EXPECT_EQ(first_log.find("episode 3 of 5"), std::string::npos) << first_log;

  Process second(coordinator_argv, dir / "coordinator2.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(5, 3, dds::In(120s))) << second.Log() << nodes.Log();
  EXPECT_EQ(ExitCode(second.Wait(dds::In(30s))), 0) << second.Log();
  const std::string log = second.Log();
  EXPECT_EQ(Count(log, "resuming from checkpoint " + (out / "coordinator.ckpt").string() +
                           " after episode 2 of 5"),
            1u)
      << log;
  // Episodes 3..5 completed by the second coordinator, each once; none again.
  for (int e = 1; e <= 5; ++e) {
    EXPECT_EQ(Count(log, "episode " + std::to_string(e) + " of 5:"), e >= 3 ? 1u : 0u) << log;
  }
  std::map<std::pair<int, int>, int> want;
  for (int e = 1; e <= 5; ++e) {
    for (int a = 1; a <= 3; ++a) want[{e, a}] = 1;
  }
  EXPECT_EQ(CsvRows(out / "episodes.csv"), want);
  const coordinator::Checkpoint c =
      coordinator::LoadCheckpoint(out / "coordinator.ckpt", coordinator::RunIdentity::Of(obs.cfg));
  EXPECT_EQ(c.episodes.size(), 5u);
  EXPECT_TRUE(c.warnings.empty());
  // Exactly the numbers of the uninterrupted in-process run.
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), kConfig, overrides), "");
  EXPECT_EQ(nodes.Stop(dds::In(20s)), 128 + SIGTERM) << nodes.Log();
  EXPECT_EQ(Count(nodes.Log(), "rejected"), 0u) << nodes.Log();
}

// Real time with the tracker in the loop (deploy/config/sim_tracker.pbtxt): the tracker is
// killed with SIGKILL while the agents act. With no new pose for runtime.pose_stale_s (1 s) each
// agent says so and stops acting (on the real arena the bridge's watchdog then stops its
// robot: tests/integration/bridge); a new tracker process brings the poses back and every
// agent acts again.
TEST(Crash, TrackerKilledAgentsStopActingUntilItsPosesReturn) {
  const auto dir = TestDir("crash_tracker");
  const fs::path config = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_tracker.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=92",
                                           "runtime.mode=REAL_TIME",
                                           "runtime.auto_start=true",
                                           "runtime.frame_period_s=0.1",
                                           "runtime.decision_period_s=0.2",
                                           "runtime.pose_stale_s=1",
                                           "episode.episodes=1",
                                           "episode.iterations=6000",
                                           "episode.end_on_arrival=false",
                                           "run.out_dir=\"" + (dir / "out").string() + "\""};
  const auto cfg = config::LoadConfig(config, overrides);
  dds::Domain domain(92, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "crash-test");
  dds::QosOptions deep;
  deep.history_depth = 1000;
  dds::Reader<wire::Action> actions(participant, dds::kActionTopic, deep);
  const std::set<std::int32_t> everyone{1, 2, 3};
  // Waits until every agent has written an action; the newest action's frame per agent.
  auto all_act = [&](dds::Deadline deadline) {
    std::map<std::int32_t, std::uint32_t> frame;
    const bool ok = dds::internal::PollUntil(
        [&] {
          for (const auto& a : actions.Take()) {
            if (a.info.valid)
              frame[a.data.agent_id] = std::max(frame[a.data.agent_id], a.data.frame);
          }
          return frame.size() == everyone.size();
        },
        deadline, 5ms);
    return ok ? frame : std::map<std::int32_t, std::uint32_t>{};
  };

  Process nodes(
      NodeArgv("brids_launch", config, overrides, {"--only", "simulator,agent,coordinator"}),
      dir / "nodes.log", dir);
  const auto tracker_argv = NodeArgv("brids_tracker", config, overrides);
  auto tracker = std::make_unique<Process>(tracker_argv, dir / "tracker1.log", dir);
  ASSERT_FALSE(all_act(dds::In(90s)).empty()) << nodes.Log() << tracker->Log();

  // Counted in what the nodes log after 'offset' (a slow tracker frame before the kill is not
  // this outage).
  auto since = [&](std::size_t offset, const std::string& text) {
    const std::string log = nodes.Log();
    return offset < log.size() ? Count(log.substr(offset), text) : 0;
  };
  const std::size_t at_kill = nodes.Log().size();
  const auto killed = dds::Clock::now();
  ASSERT_EQ(::kill(tracker->pid(), SIGKILL), 0);
  EXPECT_EQ(ExitCode(tracker->Wait(dds::In(10s))), 128 + SIGKILL);
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] { return since(at_kill, "not acting until poses return") == everyone.size(); },
      dds::In(20s), 10ms))
      << nodes.Log();
  std::printf("tracker killed: all 3 agents stopped acting within %.2f s\n",
              Seconds(dds::Clock::now() - killed));
  // From now on (every agent has said it stopped) no action is written while the poses are
  // gone: an observation window of 2 s, 10 decision periods.
  actions.Take();
  std::size_t written = 0;
  dds::internal::PollUntil(
      [&] {
        for (const auto& a : actions.Take()) written += a.info.valid ? 1 : 0;
        return false;
      },
      dds::In(2s), 10ms);
  EXPECT_EQ(written, 0u) << nodes.Log();

  const std::size_t at_restart = nodes.Log().size();
  const auto restarted = dds::Clock::now();
  Process second(tracker_argv, dir / "tracker2.log", dir);
  ASSERT_FALSE(all_act(dds::In(60s)).empty()) << nodes.Log() << second.Log();
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] { return since(at_restart, "poses again after") == everyone.size(); }, dds::In(10s),
      10ms))
      << nodes.Log();
  std::printf("tracker restarted: all 3 agents acted again %.2f s later\n",
              Seconds(dds::Clock::now() - restarted));
  EXPECT_EQ(Count(nodes.Log(), "rejected"), 0u) << nodes.Log();
  EXPECT_EQ(second.Stop(dds::In(20s)), 0) << second.Log();  // the tracker stops cleanly
  EXPECT_EQ(nodes.Stop(dds::In(20s)), 128 + SIGTERM) << nodes.Log();
}

}  // namespace
}  // namespace brids::lockstep
