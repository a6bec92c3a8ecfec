// brids_launch with the shipped configs, as a user runs it: a missing or bad reward FIS, a
// launch node kind typed wrong, a shipped config copied to another folder end within 30 s with
// the documented exit status and one line naming the cause; a copy naming its shipped base runs;
// the coordinator killed (SIGKILL) mid-run is restarted by the shipped restart policy, resumes
// from its checkpoint, and the run completes with the numbers of the uninterrupted in-process
// run; the tracker killed under sim_tracker.pbtxt is restarted and the episode completes; a
// coordinator whose deployment does not come up exits at runtime.start_timeout_s.
// Domain ids 123..125, 201, 161.
#include <gtest/gtest.h>
#include <signal.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kDeploy = fs::path(BRIDS_SOURCE_DIR) / "deploy";
const fs::path kConfig = kDeploy / "config" / "sim_local.pbtxt";

struct Ended {
  int status = -1;     // brids_launch's exit status; -1 still running after 60 s (then stopped)
  double seconds = 0;  // from start to exit
  std::string log;     // stdout and stderr
};

// Runs brids_launch --config 'config' --set 'overrides'... in 'dir' until it exits (60 s at most).
Ended Launch(const fs::path& config, const std::vector<std::string>& overrides, const fs::path& dir,
             const std::string& name) {
  const auto start = std::chrono::steady_clock::now();
  Process p(NodeArgv("brids_launch", config, overrides), dir / (name + ".log"), dir);
  Ended e;
  e.status = ExitCode(p.Wait(dds::In(60s)));
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (e.status < 0) p.Stop(dds::In(20s));
  e.log = p.Log();
  std::printf("%s: brids_launch exited %d after %.2f s\n", name.c_str(), e.status, e.seconds);
  return e;
}

std::vector<std::string> LinesStartingWith(const std::string& log, const std::string& prefix) {
  std::vector<std::string> out;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) out.push_back(line);
  }
  return out;
}

std::vector<std::string> Overrides(int domain, const fs::path& out, int episodes, int iterations,
                                   const std::vector<std::string>& more = {}) {
  std::vector<std::string> o{
      "runtime.domain_id=" + std::to_string(domain), "episode.episodes=" + std::to_string(episodes),
      "episode.iterations=" + std::to_string(iterations), "run.out_dir=\"" + out.string() + "\""};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

void Write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// A reward FIS that does not exist, and one with a rule naming a term its output lacks: the
// agents refuse it (given up: the restart policy does not bring a file back), the last agent
// given up ends the run (status 1) with one line naming it and the file; nobody waits for them.
TEST(Launch, MissingOrBadRewardFisEndsTheRunWithinThirtySeconds) {
  const auto dir = TestDir("launch_bad_fis");
  std::string fis = ReadFile(kDeploy / "fuzzy" / "reward.fis");
  const std::string rule = "1 3 3, 5 (1) : 1";
  ASSERT_NE(fis.find(rule), std::string::npos);
  std::string bad = fis;
  bad.replace(bad.find(rule), rule.size(), "1 3 3, 9 (1) : 1");
  Write(dir / "bad_reward.fis", bad);
  // One rule deleted (68 of the declared 69), and the file cut after its 15th rule.
  const auto rules = fis.find("[Rules]");
  ASSERT_NE(rules, std::string::npos);
  std::vector<std::size_t> starts;  // where each rule line starts
  for (auto at = fis.find('\n', rules); at != std::string::npos; at = fis.find('\n', at + 1)) {
    if (at + 1 < fis.size() && std::isdigit(static_cast<unsigned char>(fis[at + 1])))
      starts.push_back(at + 1);
  }
  ASSERT_EQ(starts.size(), 69u);
  std::string deleted = fis;
  deleted.erase(starts[40], starts[41] - starts[40]);
  Write(dir / "rule_deleted_reward.fis", deleted);
  Write(dir / "truncated_reward.fis", fis.substr(0, starts[15]));
  for (const std::string name : {"missing_reward.fis", "bad_reward.fis", "rule_deleted_reward.fis",
                                 "truncated_reward.fis"}) {
    SCOPED_TRACE(name);
    const Ended e =
        Launch(kConfig,
               Overrides(124, dir / "out", 1, 20,
                         {"learning.reward.fis_file=\"" + (dir / name).string() + "\""}),
               dir, name);
    EXPECT_EQ(e.status, 1) << e.log;
    EXPECT_LT(e.seconds, 30) << e.log;
    const auto stopping = LinesStartingWith(e.log, "[launch] stopping:");
    ASSERT_EQ(stopping.size(), 1u) << e.log;
    EXPECT_TRUE(std::regex_search(
        stopping[0], std::regex("^\\[launch\\] stopping: agent:[123] given up \\(exited with "
                                "status [12]\\) and no agent is left \\(the run needs at least "
                                "one\\); its last error: .*" +
                                name)))
        << stopping[0];
  }
}

// A node kind typed wrong is refused when the config loads: status 2, one line, file:line:col,
// the valid kinds; nothing is started.
TEST(Launch, UnknownNodeKindIsRefusedAtLoad) {
  const auto dir = TestDir("launch_agnet");
  const fs::path config = dir / "agnet.pbtxt";
  Write(config, "base: \"" + kConfig.string() +
                    "\"\n"
                    "runtime {\n"
                    "  launch {\n"
                    "    node { kind: \"simulator\" essential: true }\n"
                    "    node { kind: \"agnet\" }\n"
                    "    node { kind: \"coordinator\" essential: true exit_ends_run: true }\n"
                    "  }\n"
                    "}\n");
  const Ended e = Launch(config, Overrides(124, dir / "out", 1, 20), dir, "agnet");
  EXPECT_EQ(e.status, 2) << e.log;
  EXPECT_LT(e.seconds, 30);
  EXPECT_EQ(e.log, "[launch] " + config.string() +
                       ":5:12: runtime.launch.node[1].kind: unknown node kind 'agnet' (valid: "
                       "agent, bridge, coordinator, dds_probe, epuck_emulator, formation, "
                       "recorder, replay, simulator, teleop, tracker, viewer, web; or set 'program' "
                       "to run another program)\n");
}

// A shipped config copied to another folder: its relative base is not there, and the one line
// says which file named it and where it looked. The copy naming its shipped base by an absolute
// path runs to its end: the base's paths (the fuzzy files) stay the base's.
TEST(Launch, ACopiedConfigNamesItsMissingBaseOrRunsWithTheBasesPaths) {
  const auto dir = TestDir("launch_copied");
  const fs::path elsewhere = dir / "elsewhere";
  fs::create_directories(elsewhere);
  fs::copy_file(kDeploy / "config" / "sim_realtime.pbtxt", elsewhere / "sim_realtime.pbtxt");
  const Ended bad =
      Launch(elsewhere / "sim_realtime.pbtxt", Overrides(125, dir / "out", 1, 20), dir, "copy");
  EXPECT_EQ(bad.status, 2) << bad.log;
  EXPECT_LT(bad.seconds, 30);
  EXPECT_EQ(bad.log, "[launch] " + (elsewhere / "sim_realtime.pbtxt").string() +
                         ":9:1: base 'sim_local.pbtxt' not found (looked in " + elsewhere.string() +
                         "; a relative base is relative to this file)\n");

  const fs::path mine = elsewhere / "mine.pbtxt";
  Write(mine, "base: \"" + kConfig.string() + "\"\nepisode { episodes: 1 iterations: 30 }\n");
  const fs::path out = dir / "out";
  const Ended good = Launch(mine, Overrides(125, out, 1, 30), dir, "mine");
  EXPECT_EQ(good.status, 0) << good.log;
  EXPECT_LT(good.seconds, 30) << good.log;
  const std::string csv = ReadFile(out / "episodes.csv");
  std::size_t rows = 0;
  std::istringstream in(csv);
  for (std::string line; std::getline(in, line);) rows += !line.empty() && line[0] != '#';
  EXPECT_EQ(rows, 4u) << csv;  // header + 1 episode x 3 agents
}

// sim_local.pbtxt as shipped: the coordinator killed with SIGKILL at frame 50 of episode 3 (of
// 4) is restarted by its restart policy, resumes after episode 2 from run.out_dir's checkpoint,
// and the run completes: brids_launch exits 0, each (episode, agent) once in episodes.csv, the
// numbers exactly those of the uninterrupted in-process run.
TEST(Launch, CoordinatorKilledUnderTheShippedConfigIsRestartedAndResumes) {
  const auto dir = TestDir("launch_coordinator");
  const fs::path out = dir / "out";
  const auto overrides = Overrides(123, out, 4, 200);
  const auto cfg = config::LoadConfig(kConfig, overrides);
  dds::Domain domain(cfg.config.runtime().domain_id(),
                     dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "launch-test");
  Collector collector(participant);
  dds::Reader<wire::Frame> frames(participant, dds::kFrameTopic, ObserverQos(64));

  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);
  const bool at_frame = dds::internal::PollUntil(
      [&] {
        for (const auto& f : frames.Take()) {
          if (f.info.valid && f.data.episode == 3 && f.data.number >= 50) return true;
        }
        return false;
      },
      dds::In(120s), 1ms);
  ASSERT_TRUE(at_frame) << launch.Log();
  const std::regex started("coordinator: started \\(pid ([0-9]+)\\)");
  std::smatch m;
  const std::string before = launch.Log();
  ASSERT_TRUE(std::regex_search(before, m, started)) << before;
  ASSERT_EQ(::kill(static_cast<pid_t>(std::stol(m[1])), SIGKILL), 0);
  const auto killed = std::chrono::steady_clock::now();

  EXPECT_TRUE(collector.WaitComplete(4, 3, dds::In(120s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(60s))), 0) << launch.Log();
  std::printf(
      "coordinator killed at frame 50 of episode 3 of 4: brids_launch exited %.2f s later\n",
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count());
  const std::string log = launch.Log();
  EXPECT_EQ(Count(log, "[launch] coordinator: killed by signal"), 1u) << log;
  EXPECT_EQ(Count(log, "[launch] coordinator: restart 1/3"), 1u) << log;
  EXPECT_EQ(Count(log, "resuming from checkpoint " + (out / "coordinator.ckpt").string() +
                           " after episode 2 of 4"),
            1u)
      << log;
  // Each episode in episodes.csv once: 3 rows (one per agent) each, 12 in all.
  std::map<std::string, int> rows;
  std::istringstream in(ReadFile(out / "episodes.csv"));
  const std::regex row("^([0-9]+),");
  for (std::string line; std::getline(in, line);) {
    if (std::regex_search(line, m, row)) ++rows[m[1]];
  }
  EXPECT_EQ(rows, (std::map<std::string, int>{{"1", 3}, {"2", 3}, {"3", 3}, {"4", 3}}));
  EXPECT_EQ(CompareWithInProcess(collector.collected(), kConfig, overrides), "");
}

// sim_tracker.pbtxt as shipped (perception in the loop; its launch list restarts the tracker),
// run in real time: the tracker killed with SIGKILL while every agent acts is restarted by its
// restart policy, the agents stop acting and act again when its poses return, and the episode
// runs to its end (brids_launch exits 0, the episode in episodes.csv with all three agents).
// Domain 201.
TEST(Launch, TrackerKilledUnderTheShippedConfigIsRestartedAndTheEpisodeCompletes) {
  const auto dir = TestDir("launch_tracker");
  const fs::path config = kDeploy / "config" / "sim_tracker.pbtxt";
  const fs::path out = dir / "out";
  const auto overrides = Overrides(201, out, 1, 400,
                                   {"runtime.mode=REAL_TIME", "runtime.auto_start=true",
                                    "runtime.pose_stale_s=1", "episode.end_on_arrival=false"});
  const auto cfg = config::LoadConfig(config, overrides);
  dds::Domain domain(201, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "launch-test");
  dds::Reader<wire::Action> actions(participant, dds::kActionTopic, ObserverQos(1000));
  Process launch(NodeArgv("brids_launch", config, overrides), dir / "launch.log", dir);
  std::set<std::int32_t> acted;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (const auto& a : actions.Take()) {
          if (a.info.valid) acted.insert(a.data.agent_id);
        }
        return acted.size() == 3;
      },
      dds::In(90s), 5ms))
      << launch.Log();
  const std::regex started("tracker: started \\(pid ([0-9]+)\\)");
  std::smatch m;
  const std::string before = launch.Log();
  ASSERT_TRUE(std::regex_search(before, m, started)) << before;
  const std::size_t at_kill = before.size();
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(static_cast<pid_t>(std::stol(m[1])), SIGKILL), 0);
  auto since_kill = [&](const std::string& text) {
    const std::string log = launch.Log();
    return at_kill < log.size() ? Count(log.substr(at_kill), text) : 0;
  };
  ASSERT_TRUE(dds::internal::PollUntil([&] { return since_kill("poses again after") == 3; },
                                       dds::In(60s), 20ms))
      << launch.Log();
  std::printf("tracker killed: all 3 agents acted on poses again %.2f s later\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count());
  EXPECT_EQ(since_kill("[launch] tracker: restart 1/3"), 1u) << launch.Log();
  EXPECT_EQ(since_kill("not acting until poses return"), 3u) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(90s))), 0) << launch.Log();
  std::istringstream in(ReadFile(out / "episodes.csv"));
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line);) rows += line.rfind("1,", 0) == 0;
  EXPECT_EQ(rows, 3u) << ReadFile(out / "episodes.csv");
}

// A coordinator started without its deployment (no agent, no simulator), and one with agent 1
// of 2 only: it waits runtime.start_timeout_s (2 s here), then exits 1 with one error line
// naming the agents and the simulator that are missing. Before, it logged "waiting for the
// deployment" every 2 s for ever. Domain 161.
TEST(Launch, ACoordinatorWhoseDeploymentDoesNotComeUpExitsAtItsStartTimeout) {
  const auto dir = TestDir("launch_start_timeout");
  const auto overrides =
      Overrides(161, dir / "out", 1, 20, {"episode.agents=2", "runtime.start_timeout_s=2"});
  struct Case {
    int agents_started;
    std::string missing;
  };
  for (const Case& c : {Case{0, "agents 1, 2 and the simulator are missing"},
                        Case{1, "agent 2 and the simulator are missing"}}) {
    SCOPED_TRACE(c.missing);
    std::optional<Process> agent;
    if (c.agents_started == 1) {
      agent.emplace(NodeArgv("brids_agent", kConfig, overrides, {"--agent-id", "1"}),
                    dir / "agent1.log", dir);
      ASSERT_TRUE(agent->WaitForLog("agent 1 ready", dds::In(20s))) << agent->Log();
    }
    const auto start = std::chrono::steady_clock::now();
    Process coordinator(NodeArgv("brids_coordinator", kConfig, overrides),
                        dir / ("coordinator" + std::to_string(c.agents_started) + ".log"), dir);
    const int status = ExitCode(coordinator.Wait(dds::In(30s)));
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("coordinator with %d of 2 agents and no simulator: exit %d after %.2f s\n",
                c.agents_started, status, s);
    const std::string log = coordinator.Log();
    EXPECT_EQ(status, 1) << log;
    EXPECT_GE(s, 2.0) << log;
    EXPECT_LT(s, 10.0) << log;
    EXPECT_EQ(Count(log, " error "), 1u) << log;
    EXPECT_NE(
        log.find("The deployment was not on the bus within runtime.start_timeout_s (2.0 s): " +
                 c.missing + ", so the coordinator exits."),
        std::string::npos)
        << log;
  }
}

}  // namespace
}  // namespace brids::lockstep
