// Crash tolerance over real processes: an agent killed with SIGKILL mid-episode (the lockstep
// goes on with the survivors, the restarted agent rejoins at the next episode from its
// checkpoint), or dead before its first action (stepped around all the same), the coordinator
// killed with SIGKILL and restarted (it resumes from its checkpoint; every episode is accounted
// exactly once), the tracker killed in a real-time run (the agents stop acting until its poses
// return), and the simulator killed mid-episode in lockstep (the episode runs again from its
// start when a simulator is back; also with the tracker in the loop). Domain ids 90..99.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <map>
#include <optional>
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
  explicit Observer(const std::vector<std::string>& overrides, const fs::path& config = kConfig)
      : cfg(config::LoadConfig(config, overrides)),
        domain(cfg.config.runtime().domain_id(), dds::CycloneXml(cfg.config.runtime().network())),
        participant(domain, "crash-test"),
        collector(participant) {}
  config::LoadedConfig cfg;
  dds::Domain domain;
  dds::Participant participant;
  Collector collector;
};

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

// A lockstep run of sim_local on 'domain': 'iterations' x 'episodes', run.out_dir 'out'.
std::vector<std::string> RunOverrides(int domain, int iterations, int episodes, const fs::path& out,
                                      const std::vector<std::string>& more = {}) {
  std::vector<std::string> o{"runtime.domain_id=" + std::to_string(domain),
                             "episode.iterations=" + std::to_string(iterations),
                             "episode.episodes=" + std::to_string(episodes),
                             "run.out_dir=\"" + out.string() + "\""};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

// A reader keeping 64 samples (nothing a fast run writes is replaced before it is taken).
template <typename T>
dds::Reader<T> DeepReader(const Observer& obs, const dds::TopicDef<T>& topic) {
  return dds::Reader<T>(obs.participant, topic, ObserverQos(64));
}

// Waits until 'frames' has a frame of 'episode' numbered 'number' or later.
bool WaitForFrame(dds::Reader<wire::Frame>& frames, std::uint32_t episode, std::uint32_t number,
                  dds::Deadline deadline) {
  return dds::internal::PollUntil(
      [&] {
        for (const auto& f : frames.Take()) {
          if (f.info.valid && f.data.episode == episode && f.data.number >= number) return true;
        }
        return false;
      },
      deadline, 1ms);
}

// How many actions 'actions' gets over 'window' (an observation window: nothing should come).
std::size_t ActionsWithin(dds::Reader<wire::Action>& actions, std::chrono::milliseconds window) {
  actions.Take();
  std::size_t written = 0;
  dds::internal::PollUntil(
      [&] {
        for (const auto& a : actions.Take()) written += a.info.valid ? 1 : 0;
        return false;
      },
      dds::In(window), 10ms);
  return written;
}

// Every (episode, agent) of a run once, as CsvRows counts them.
std::map<std::pair<int, int>, int> EachOnce(int episodes, int agents) {
  std::map<std::pair<int, int>, int> want;
  for (int e = 1; e <= episodes; ++e) {
    for (int a = 1; a <= agents; ++a) want[{e, a}] = 1;
  }
  return want;
}

// 'records' hold episodes 1..episodes, each with every agent but for 'without': agent 2 absent
// (named), agents 1 and 3 live.
void ExpectAgent2AbsentOnlyFrom(const std::map<std::uint32_t, wire::EpisodeRecord>& records,
                                std::size_t episodes, std::uint32_t without) {
  ASSERT_EQ(records.size(), episodes);
  for (const auto& [episode, r] : records) {
    const bool absent = episode == without;
    EXPECT_EQ(r.absent_agent_ids,
              absent ? std::vector<std::int32_t>{2} : std::vector<std::int32_t>{})
        << "episode " << episode;
    EXPECT_EQ(r.live_agent_ids,
              absent ? (std::vector<std::int32_t>{1, 3}) : (std::vector<std::int32_t>{1, 2, 3}))
        << "episode " << episode;
  }
}

// Lines of 'log' (from 'offset' on) with both 'node' (a log name, "[agent-1]") and 'text'.
std::size_t LinesWith(const std::string& log, const std::string& node, const std::string& text,
                      std::size_t offset = 0) {
  std::istringstream in(offset < log.size() ? log.substr(offset) : std::string());
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) {
    n += line.find(node) != std::string::npos && line.find(text) != std::string::npos ? 1 : 0;
  }
  return n;
}

// The seeds in a simulator's "episode N starts (seed S" lines, in order.
std::vector<std::string> StartSeeds(const std::string& log, std::uint32_t episode) {
  const std::regex line("episode " + std::to_string(episode) + " starts \\(seed ([0-9]+)");
  std::vector<std::string> seeds;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it) {
    seeds.push_back((*it)[1].str());
  }
  return seeds;
}

// Waits for 'text' in the process's log; the time it took from 'since' (-1 s if it never came).
double SecondsUntilLog(const Process& p, const std::string& text, dds::Deadline since) {
  if (!p.WaitForLog(text, dds::In(30s))) return -1;
  return Seconds(dds::Clock::now() - since);
}

// A coordinator restarted after episode 'done' of 'episodes' ('log': its log): it resumed from
// the checkpoint in 'out' and completed episodes done+1.. once each and none before; the run's
// episodes.csv has each (episode, agent) of the 3 agents once.
void ExpectResumedAfter(const std::string& log, const fs::path& out, int done, int episodes) {
  const std::string of = " of " + std::to_string(episodes);
  EXPECT_EQ(Count(log, "resuming from checkpoint " + (out / "coordinator.ckpt").string() +
                           " after episode " + std::to_string(done) + of),
            1u)
      << log;
  for (int e = 1; e <= episodes; ++e) {
    EXPECT_EQ(Count(log, "episode " + std::to_string(e) + of + ":"), e > done ? 1u : 0u) << log;
  }
  EXPECT_EQ(CsvRows(out / "episodes.csv"), EachOnce(episodes, 3));
}

// Agent 2 is killed with SIGKILL at frame 50 of episode 2 (of 4). The simulator and the
// coordinator notice through liveliness, episode 2 completes with agents 1 and 3 (named
// absent: agent 2; weights renormalised over 1 and 3), the launcher restarts agent 2, it sits
// the rest of episode 2 out and rejoins at episode 3 from its checkpoint (its table after
// episode 1, which is the merged table it received), and the run completes. The learners
// keep a replay memory (learning.q.replay_memory_episodes 2, a replay after each merge): the
// checkpoint holds it, so agent 2 resumes remembering episode 1 (policy_file_test shows that
// a learner so resumed goes on exactly as the one that wrote the file).
TEST(Crash, AgentKilledMidEpisodeRejoinsFromItsCheckpoint) {
  const auto dir = TestDir("crash_agent");
  const fs::path out = dir / "out";
  const auto overrides =
      RunOverrides(90, 200, 4, out,
                   {"learning.q.replay_memory_episodes=2", "learning.q.replay_sweeps=1",
                    "learning.q.replay_sweeps_after_merge=1"});
  Observer obs(overrides);
  auto actions = DeepReader(obs, dds::kActionTopic);
  auto tables = DeepReader(obs, dds::kQTableTopic);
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
  ExpectAgent2AbsentOnlyFrom(records, 4, 2);
  for (const auto& [episode, r] : records) {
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
  EXPECT_EQ(Count(log, "resumed from checkpoint " + checkpoint.string() +
                           " (its table after episode 1, 1 remembered episode(s) for replay)"),
            1u)
      << log;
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
  const auto overrides = RunOverrides(91, 200, 5, out);
  Observer obs(overrides);
  dds::Reader<wire::Frame> frames(obs.participant, dds::kFrameTopic);
  auto nodes_argv = NodeArgv("brids_launch", kConfig, overrides, {"--only", "simulator,agent"});
  Process nodes(nodes_argv, dir / "nodes.log", dir);
  const auto coordinator_argv = NodeArgv("brids_coordinator", kConfig, overrides);
  auto first = std::make_unique<Process>(coordinator_argv, dir / "coordinator1.log", dir);
  ASSERT_TRUE(WaitForFrame(frames, 3, 50, dds::In(120s))) << first->Log() << nodes.Log();
  ASSERT_EQ(::kill(first->pid(), SIGKILL), 0);
  EXPECT_EQ(ExitCode(first->Wait(dds::In(10s))), 128 + SIGKILL);
  const std::string first_log = first->Log();
  EXPECT_EQ(first_log.find("episode 3 of 5"), std::string::npos) << first_log;

  Process second(coordinator_argv, dir / "coordinator2.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(5, 3, dds::In(120s))) << second.Log() << nodes.Log();
  EXPECT_EQ(ExitCode(second.Wait(dds::In(30s))), 0) << second.Log();
  const std::string log = second.Log();
  ExpectResumedAfter(log, out, 2, 5);
  const coordinator::Checkpoint c =
      coordinator::LoadCheckpoint(out / "coordinator.ckpt", coordinator::RunIdentity::Of(obs.cfg));
  EXPECT_EQ(c.episodes.size(), 5u);
  EXPECT_TRUE(c.warnings.empty());
  // Exactly the numbers of the uninterrupted in-process run.
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), kConfig, overrides), "");
  EXPECT_EQ(nodes.Stop(dds::In(20s)), 128 + SIGTERM) << nodes.Log();
  EXPECT_EQ(Count(nodes.Log(), "rejected"), 0u) << nodes.Log();
}

// Real time (deploy/config/sim_realtime.pbtxt, each episode started by the operator): the
// coordinator is killed with SIGKILL during episode 2 (of 3) and started again by hand. It
// resumes from its checkpoint after episode 1, sees episode 2 under way and collects it without
// another START_EPISODE; episode 3 waits for the operator again; each episode is recorded once
// (3 x 10 s).
// (Before, the restarted coordinator waited for a START while episode 2 ran to its end
// unrecorded.) Domain 97.
TEST(Crash, RealTimeCoordinatorRestartedMidEpisodeCollectsTheEpisodeUnderWay) {
  const auto dir = TestDir("crash_coordinator_realtime");
  const fs::path out = dir / "out";
  const fs::path config = kConfig.parent_path() / "sim_realtime.pbtxt";
  // 100 frames of 0.1 s: after the kill at frame 10 of episode 2, 9 s for the new coordinator
  // to start, resume (up to 2 s) and see the episode's frames before it ends.
  const auto overrides = RunOverrides(
      97, 100, 3, out, {"episode.end_on_arrival=false", "runtime.episode_timeout_s=0"});
  Observer obs(overrides, config);
  auto frames = DeepReader(obs, dds::kFrameTopic);
  dds::Writer<wire::OperatorCommand> console(obs.participant, dds::kOperatorTopic);
  Process nodes(NodeArgv("brids_launch", config, overrides, {"--only", "simulator,agent"}),
                dir / "nodes.log", dir);
  const auto coordinator_argv = NodeArgv("brids_coordinator", config, overrides);
  auto first = std::make_unique<Process>(coordinator_argv, dir / "coordinator1.log", dir);
  // The operator starts episode n once the coordinator waits for it (written again each
  // second until it says so: a command written before its reader matched would be lost).
  const auto operator_starts = [&](Process& coordinator, int n) {
    const std::string waiting = "episode " + std::to_string(n) + ": waiting for the operator";
    const std::string started = "episode " + std::to_string(n) + ": started by operator 300";
    return coordinator.WaitForLog(waiting, dds::In(60s)) &&
           dds::internal::PollUntil(
               [&] {
                 if (coordinator.Log().find(started) != std::string::npos) return true;
                 console.Write(
                     {.command = wire::OperatorCommandKind::kStartEpisode, .source_id = 300});
                 return false;
               },
               dds::In(20s), 1s);
  };
  ASSERT_TRUE(operator_starts(*first, 1)) << first->Log() << nodes.Log();
  ASSERT_TRUE(operator_starts(*first, 2)) << first->Log() << nodes.Log();
  ASSERT_TRUE(WaitForFrame(frames, 2, 10, dds::In(60s))) << first->Log() << nodes.Log();
  ASSERT_EQ(::kill(first->pid(), SIGKILL), 0);
  EXPECT_EQ(ExitCode(first->Wait(dds::In(10s))), 128 + SIGKILL);
  const std::string first_log = first->Log();
  EXPECT_EQ(Count(first_log, "episode 1 of 3:"), 1u) << first_log;
  EXPECT_EQ(Count(first_log, "episode 2 of 3:"), 0u) << first_log;

  Process second(coordinator_argv, dir / "coordinator2.log", dir);
  ASSERT_TRUE(
      second.WaitForLog("episode 2 is under way (started before this coordinator)", dds::In(60s)))
      << second.Log() << nodes.Log();
  ASSERT_TRUE(operator_starts(second, 3)) << second.Log() << nodes.Log();
  ASSERT_TRUE(obs.collector.WaitComplete(3, 3, dds::In(60s))) << second.Log() << nodes.Log();
  EXPECT_EQ(ExitCode(second.Wait(dds::In(30s))), 0) << second.Log();
  const std::string log = second.Log();
  ExpectResumedAfter(log, out, 1, 3);
  EXPECT_EQ(Count(log, "episode 2: waiting for the operator"), 0u) << log;
  EXPECT_EQ(obs.collector.collected().records.size(), 3u);
  EXPECT_EQ(nodes.Stop(dds::In(20s)), 128 + SIGTERM) << nodes.Log();
  EXPECT_EQ(Count(nodes.Log() + log, "] rejected "), 0u) << nodes.Log() << log;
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
  EXPECT_EQ(ActionsWithin(actions, 2s), 0u) << nodes.Log();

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

// Lockstep: the simulator is killed with SIGKILL at frame 100 of episode 2 (of 4). The
// coordinator and every agent notice through liveliness and each agent says so once; the
// coordinator aborts the attempt (every agent puts its learner back to the episode's start).
// A simulator back brings the frames back: episode 2 runs again from frame 0 with the same
// seed, its record says interrupted_attempts 1, each episode is completed and counted once, and
// the run's numbers and the agents' final tables are exactly those of the uninterrupted
// in-process run.
// After episode 2 of 'episodes' was cut off once (the simulator lost) and run again: it started
// again with the seed it had ('simulator_log': every simulator process's log); its record names
// the one interrupted attempt, nobody is absent, each episode was completed and counted once
// (in the coordinator's 'log' and in 'out'/episodes.csv).
void ExpectEpisode2RunAgain(const Collected& got, std::uint32_t episodes,
                            const std::string& simulator_log, const std::string& log,
                            const fs::path& out) {
  const auto seeds = StartSeeds(simulator_log, 2);
  EXPECT_GE(seeds.size(), 2u) << simulator_log;
  EXPECT_EQ(std::set<std::string>(seeds.begin(), seeds.end()).size(), 1u) << simulator_log;
  ASSERT_EQ(got.records.size(), episodes);
  for (const auto& [episode, r] : got.records) {
    EXPECT_EQ(r.interrupted_attempts, episode == 2 ? 1u : 0u) << "episode " << episode;
    EXPECT_EQ(r.absent_agent_ids, std::vector<std::int32_t>{}) << "episode " << episode;
  }
  const std::string of = " of " + std::to_string(episodes) + ":";
  for (std::uint32_t e = 1; e <= episodes; ++e) {
    EXPECT_EQ(Count(log, "episode " + std::to_string(e) + of), 1u) << log;
  }
  EXPECT_EQ(CsvRows(out / "episodes.csv"), EachOnce(static_cast<int>(episodes), 3));
}

enum class SimulatorBack {
  kByHand,      // a new process started by hand once the coordinator has aborted the attempt
  kByLauncher,  // the launcher's restart policy, 0.5 s after the kill: before the old
                // process's liveliness lease ran out, so it may start the episode from the START
                // it finds on the bus and be stopped by the ABORT
};
void SimulatorKilledMidEpisode(const std::string& name, int domain, SimulatorBack back) {
  const bool by_hand = back == SimulatorBack::kByHand;
  const auto dir = TestDir(name);
  const fs::path out = dir / "out";
  // By the launcher: sim_local's nodes, the simulator with a restart policy.
  const auto overrides = RunOverrides(
      domain, 300, 4, out,
      by_hand ? std::vector<std::string>{}
              : std::vector<std::string>{
                    "runtime.launch.node={kind: \"simulator\" essential: true restart { mode: "
                    "ON_FAILURE }},{kind: \"agent\"},{kind: \"coordinator\" essential: true "
                    "exit_ends_run: true}"});
  Observer obs(overrides);
  auto frames = DeepReader(obs, dds::kFrameTopic);
  auto actions = DeepReader(obs, dds::kActionTopic);
  Process nodes(NodeArgv("brids_launch", kConfig, overrides,
                         by_hand ? std::vector<std::string>{"--only", "agent,coordinator"}
                                 : std::vector<std::string>{}),
                dir / "nodes.log", dir);
  const auto simulator_argv = NodeArgv("brids_simulator", kConfig, overrides);
  std::unique_ptr<Process> first, second;  // by hand
  if (by_hand) first = std::make_unique<Process>(simulator_argv, dir / "simulator1.log", dir);
  auto simulator_log = [&] {
    return by_hand ? first->Log() + (second ? second->Log() : "") : nodes.Log();
  };
  ASSERT_TRUE(WaitForFrame(frames, 2, 100, dds::In(120s))) << simulator_log() << nodes.Log();
  const pid_t pid = by_hand ? first->pid() : StartedPid(nodes.Log(), "simulator", 1);
  ASSERT_GT(pid, 0) << nodes.Log();
  const std::size_t at_kill = nodes.Log().size();
  const auto killed = dds::Clock::now();
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  if (by_hand) {
    EXPECT_EQ(ExitCode(first->Wait(dds::In(10s))), 128 + SIGKILL);
  } else {
    ASSERT_TRUE(nodes.WaitForLog("simulator: killed by signal", dds::In(10s))) << nodes.Log();
  }
  frames.Take();  // the killed process's

  // Noticed through liveliness: the coordinator aborts the attempt, every agent says it.
  const double coord_s = SecondsUntilLog(
      nodes, "episode 2: the simulator is gone (its frame writer lost liveliness)", killed);
  const std::string gone = "lost liveliness (the simulator or tracker is gone)";
  const std::string aborted = "episode 2 aborted: table back to its start";
  auto agents_say = [&](const std::string& text, std::size_t offset) {
    const std::string log = nodes.Log();
    for (int a = 1; a <= 3; ++a) {
      if (LinesWith(log, "[agent-" + std::to_string(a) + "]", text, offset) == 0) return false;
    }
    return true;
  };
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] { return agents_say(gone, at_kill) && agents_say(aborted, at_kill); }, dds::In(20s),
      10ms))
      << nodes.Log();
  std::printf(
      "simulator killed: the coordinator noticed after %.2f s, all 3 agents within %.2f s\n",
      coord_s, Seconds(dds::Clock::now() - killed));
  EXPECT_GE(coord_s, 0) << nodes.Log();
  EXPECT_LE(coord_s, 2.0) << nodes.Log();

  const std::size_t at_restart = nodes.Log().size();
  auto restarted = killed;
  if (by_hand) {
    // No agent acts without frames: none writes an action in a 1 s window.
    EXPECT_EQ(ActionsWithin(actions, 1s), 0u) << nodes.Log();
    restarted = dds::Clock::now();
    second = std::make_unique<Process>(simulator_argv, dir / "simulator2.log", dir);
  }
  // Resumed: every agent acted on the rerun's frame 0 and the new simulator stepped.
  ASSERT_TRUE(WaitForFrame(frames, 2, 1, dds::In(60s))) << simulator_log() << nodes.Log();
  std::printf("simulator %s: episode 2 ran again (frame 1) %.2f s later\n",
              by_hand ? "started again by hand" : "killed, restarted by the launcher",
              Seconds(dds::Clock::now() - restarted));

  ASSERT_TRUE(obs.collector.WaitComplete(4, 3, dds::In(180s))) << simulator_log() << nodes.Log();
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(30s))), 0) << nodes.Log();
  if (by_hand) {
    EXPECT_EQ(second->Stop(dds::In(20s)), 0) << second->Log();
  }
  const std::string log = nodes.Log();
  if (!by_hand) {
    EXPECT_GT(StartedPid(log, "simulator", 2), 0) << log;
    EXPECT_EQ(StartedPid(log, "simulator", 3), 0) << log;
  }

  // Each agent said "gone" and "aborted" once during the run (when the launcher stops every
  // node at the end, its simulator may exit before an agent does, which that agent logs too);
  // by hand (no simulator for a while) also "frames again" once.
  const std::string run_log = log.substr(0, log.find("[launch] stopping:"));
  for (int a = 1; a <= 3; ++a) {
    const std::string node = "[agent-" + std::to_string(a) + "]";
    EXPECT_EQ(LinesWith(run_log, node, gone), 1u) << node << "\n" << log;
    EXPECT_EQ(LinesWith(log, node, aborted), 1u) << node << "\n" << log;
    if (by_hand) {
      EXPECT_EQ(LinesWith(log, node, "frames again", at_restart), 1u) << node << "\n" << log;
    }
  }
  ExpectEpisode2RunAgain(obs.collector.collected(), 4, simulator_log(), log, out);
  EXPECT_EQ(Count(log, "run again after 1 interrupted attempt(s)"), 1u) << log;
  EXPECT_EQ(Count(log, "episode 2: interrupted 1 time (simulator lost)"), 1u) << log;
  const coordinator::Checkpoint c =
      coordinator::LoadCheckpoint(out / "coordinator.ckpt", coordinator::RunIdentity::Of(obs.cfg));
  ASSERT_EQ(c.episodes.size(), 4u);
  EXPECT_EQ(c.episodes[1].record.interrupted_attempts, 1u);

  // Nothing of the partial attempt leaked: exactly the uninterrupted in-process run's numbers,
  // and every agent's final table (its policy file) is the last merged table.
  EXPECT_EQ(CompareWithInProcess(obs.collector.collected(), kConfig, overrides), "");
  const auto& merged = obs.collector.collected().merged;
  for (std::int32_t id = 1; id <= 3; ++id) {
    agents::PolicyProvenance saved;
    const agents::QTable table =
        agents::LoadPolicy(out / ("policy_agent" + std::to_string(id) + ".pb"), 640, 8, &saved);
    EXPECT_EQ(saved.episode, 4u) << "agent " << id;
    ASSERT_EQ(merged.count({id, 4}), 1u) << "agent " << id;
    EXPECT_EQ(
        std::vector<double>(table.values().data(), table.values().data() + table.values().size()),
        merged.at({id, 4}).values)
        << "agent " << id;
  }
  EXPECT_EQ(Count(log, "rejected"), 0u) << log;
  EXPECT_EQ(Count(simulator_log(), "rejected"), 0u) << simulator_log();
}

TEST(Crash, SimulatorKilledMidEpisodeAndStartedByHandRunsTheEpisodeAgain) {
  SimulatorKilledMidEpisode("crash_simulator", 93, SimulatorBack::kByHand);
}

TEST(Crash, SimulatorKilledMidEpisodeAndRestartedByTheLauncherRunsTheEpisodeAgain) {
  SimulatorKilledMidEpisode("crash_simulator_launcher", 95, SimulatorBack::kByLauncher);
}

// Lockstep with the tracker in the loop (deploy/config/sim_tracker.pbtxt): the frames are the
// tracker's, so the coordinator watches the simulator's brids/truth writer too. The simulator
// is killed with SIGKILL at frame 15 of episode 2 (of 3): the coordinator notices within 2 s
// and aborts the attempt, the tracker forgets it, a simulator started by hand runs episode 2
// again from frame 0 with the same seed, the tracker tracks the run again, and the run
// completes with each episode counted once, episode 2's record naming 1 interrupted attempt.
// (Before, the coordinator saw the tracker's frame writer alive and waited for ever.) Domain 96.
TEST(Crash, SimulatorKilledWithTheTrackerInTheLoopRunsTheEpisodeAgain) {
  const auto dir = TestDir("crash_simulator_in_the_loop");
  const fs::path out = dir / "out";
  const fs::path config = kConfig.parent_path() / "sim_tracker.pbtxt";
  const auto overrides = RunOverrides(96, 30, 3, out);
  Observer obs(overrides, config);
  auto frames = DeepReader(obs, dds::kFrameTopic);
  Process nodes(
      NodeArgv("brids_launch", config, overrides, {"--only", "tracker,agent,coordinator"}),
      dir / "nodes.log", dir);
  const auto simulator_argv = NodeArgv("brids_simulator", config, overrides);
  auto first = std::make_unique<Process>(simulator_argv, dir / "simulator1.log", dir);
  ASSERT_TRUE(WaitForFrame(frames, 2, 15, dds::In(180s))) << first->Log() << nodes.Log();
  const std::size_t at_kill = nodes.Log().size();
  const auto killed = dds::Clock::now();
  ASSERT_EQ(::kill(first->pid(), SIGKILL), 0);
  EXPECT_EQ(ExitCode(first->Wait(dds::In(10s))), 128 + SIGKILL);
  const double coord_s = SecondsUntilLog(
      nodes, "episode 2: the simulator is gone (its truth writer lost liveliness)", killed);
  std::printf("simulator killed (tracker in the loop): the coordinator noticed after %.2f s\n",
              coord_s);
  EXPECT_GE(coord_s, 0) << nodes.Log();
  EXPECT_LE(coord_s, 2.0) << nodes.Log();
  ASSERT_TRUE(nodes.WaitForLog("episode 2 aborted after frame", dds::In(20s))) << nodes.Log();
  const std::size_t at_restart = nodes.Log().size();
  auto second = std::make_unique<Process>(simulator_argv, dir / "simulator2.log", dir);
  ASSERT_TRUE(obs.collector.WaitComplete(3, 3, dds::In(240s)))
      << first->Log() << second->Log() << nodes.Log();
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(30s))), 0) << nodes.Log();
  EXPECT_EQ(second->Stop(dds::In(20s)), 0) << second->Log();

  const std::string log = nodes.Log();
  EXPECT_EQ(LinesWith(log, "[tracker]", "episode 2 aborted after frame", at_kill), 1u) << log;
  for (int a = 1; a <= 3; ++a) {
    EXPECT_EQ(LinesWith(log, "[agent-" + std::to_string(a) + "]",
                        "episode 2 aborted: table back to its start", at_kill),
              1u)
        << log;
  }
  EXPECT_EQ(LinesWith(log, "[coordinator]", "a simulator is back", at_restart), 1u) << log;
  ExpectEpisode2RunAgain(obs.collector.collected(), 3, first->Log() + second->Log(), log, out);
  EXPECT_EQ(Count(log, "] rejected "), 0u) << log;  // (the summaries say "0 rejected frames")
}

// An agent dead before its first action: with runtime.observers 1 and no pose or frame reader
// in this process, the simulator holds frame 0 of episode 1 back for 20 s (10 s for each);
// once it has matched every agent's action writer (its pose-reader warning) agent 2 is frozen
// with SIGSTOP — to DDS as dead as a killed process, and the launcher does not restart it.
// The simulator knows its writer by its label and counts it gone as it would an agent that
// died later, instead of waiting for it for ever; the coordinator completes episode 1 with
// agents 1 and 3 and names agent 2 absent, in the record and in the printed table.
TEST(Crash, AgentDeadBeforeItsFirstActionIsSteppedAround) {
  const auto dir = TestDir("crash_agent_before_acting");
  const auto overrides = RunOverrides(94, 100, 1, dir / "out", {"runtime.observers=1"});
  Observer obs(overrides);
  auto actions = DeepReader(obs, dds::kActionTopic);  // the agents' observer
  Process nodes(NodeArgv("brids_launch", kConfig, overrides), dir / "nodes.log", dir);
  // The simulator's wait for runtime.observers' pose reader, which this observer has not: before
  // frame 0 (agents read no brids/pose, a frame carries its poses), so before agent 2 acts.
  ASSERT_TRUE(nodes.WaitForLog("brids/pose: 0 of 1 readers matched", dds::In(60s))) << nodes.Log();
  const pid_t agent2 = StartedPid(nodes.Log(), "agent:2", 1);
  ASSERT_GT(agent2, 0) << nodes.Log();
  ASSERT_EQ(::kill(agent2, SIGSTOP), 0);
  ASSERT_TRUE(nodes.WaitForLog(
      "agent 2 is gone (its action writer lost liveliness before it acted)", dds::In(60s)))
      << nodes.Log();
  ASSERT_TRUE(dds::internal::PollUntil(  // no merged table for agent 2: not WaitComplete
      [&] {
        obs.collector.Poll();
        return obs.collector.collected().records.count(1) != 0;
      },
      dds::In(60s), 10ms))
      << nodes.Log();
  ASSERT_EQ(::kill(agent2, SIGKILL), 0);
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(30s))), 0) << nodes.Log();
  const std::string log = nodes.Log();
  ExpectAgent2AbsentOnlyFrom(obs.collector.collected().records, 1, 1);
  EXPECT_EQ(obs.collector.collected().records.at(1).absent_reasons,
            std::vector<std::string>{"its process is gone (its statistics writer lost liveliness) "
                                     "before it sent its statistics and Q-table"});
  for (const auto& a : actions.Take()) {
    EXPECT_NE(a.data.agent_id, 2) << "agent 2 acted at frame " << a.data.frame;
  }
  EXPECT_EQ(Count(log, "agent 2 is gone (its action writer"), 1u) << log;
  EXPECT_EQ(Count(log, "agent 2 is gone (its statistics writer lost liveliness)"), 1u) << log;
  EXPECT_EQ(Count(log, "episode 1: absent agents 2"), 1u) << log;  // the printed table
  EXPECT_EQ(Count(log, "rejected"), 0u) << log;
}

// A learner gone before its announcement reached the coordinator: its latched first
// brids/episode_stats sample comes up to a heartbeat after its writer matched (under shared
// memory not at all), and the coordinator counts an agent for the START once its own writer is
// matched. Here agent 3 is two silent writers of this process labelled as agent 3's own
// (brids/episode_stats, brids/action): the run starts with it, the simulator waits for its
// first action, then the writers are deleted. The simulator steps around it and the
// coordinator records episode 1 without it ("its process is gone") at once. Before, only
// writers that had announced themselves were watched for loss, and the episode waited out
// runtime.collect_timeout_s (30 s here; PartialSums.AHostKilledMidEpisode... failed so 2 runs
// in 12). Domain 97.
TEST(Crash, AgentGoneBeforeItsAnnouncementCameIsAbsentWithoutTheCollectTimeout) {
  const auto dir = TestDir("crash_agent_unannounced");
  const auto overrides = RunOverrides(97, 100, 1, dir / "out", {"runtime.collect_timeout_s=30"});
  Observer obs(overrides);
  dds::Reader<wire::Frame> frames(obs.participant, dds::kFrameTopic);
  dds::QosOptions label;
  label.user_data = dds::AgentLabel(3);
  std::optional<dds::Participant> agent3(std::in_place, obs.domain, "silent-agent-3");
  std::optional<dds::Writer<wire::EpisodeStats>> stats(std::in_place, *agent3,
                                                       dds::kEpisodeStatsTopic, label);
  std::optional<dds::Writer<wire::Action>> action(std::in_place, *agent3, dds::kActionTopic, label);
  // Read as an agent's are, so neither the coordinator's START nor frame 0 waits for them.
  std::optional<dds::Reader<wire::EpisodeControl>> control(std::in_place, *agent3,
                                                           dds::kEpisodeTopic);
  std::optional<dds::Reader<wire::Frame>> agent3_frames(std::in_place, *agent3, dds::kFrameTopic);
  Process nodes(NodeArgv("brids_launch", kConfig, overrides,
                         {"--only", "simulator,coordinator,agent:1,agent:2"}),
                dir / "nodes.log", dir);
  ASSERT_TRUE(WaitForFrame(frames, 1, 0, dds::In(60s))) << nodes.Log();
  agent3_frames.reset();
  control.reset();
  action.reset();
  stats.reset();
  agent3.reset();
  const auto gone = dds::Clock::now();
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        obs.collector.Poll();
        return obs.collector.collected().records.count(1) != 0;
      },
      dds::In(20s), 10ms))
      << nodes.Log();
  EXPECT_LT(dds::Clock::now() - gone, 10s);
  const wire::EpisodeRecord& r = obs.collector.collected().records.at(1);
  EXPECT_EQ(r.live_agent_ids, (std::vector<std::int32_t>{1, 2}));
  EXPECT_EQ(r.absent_agent_ids, std::vector<std::int32_t>{3});
  EXPECT_EQ(r.absent_reasons,
            std::vector<std::string>{"its process is gone (its statistics writer lost liveliness) "
                                     "before it sent its statistics and Q-table"});
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(30s))), 0) << nodes.Log();
  const std::string log = nodes.Log();
  EXPECT_EQ(Count(log,
                  "agent 3 is gone (its statistics writer lost liveliness before its "
                  "announcement came)"),
            1u)
      << log;
  EXPECT_EQ(Count(log, "waited runtime.collect_timeout_s"), 0u) << log;
}

}  // namespace
}  // namespace brids::lockstep
