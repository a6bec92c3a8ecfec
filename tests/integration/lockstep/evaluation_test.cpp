// Evaluation mode over real processes: a short lockstep training run leaves
// run.out_dir/policy_agent<N>.pb (equal to the last merged tables); two evaluation runs on
// those policies (learning.evaluation.policy_file) with the same seed give identical
// per-episode metrics, every agent's published table stays the loaded one, and every action on
// the wire is a greedy action of the loaded table in the state the agent saw (no
// exploration, although epsilon is 0.1); the in-process runner writes the same policy files;
// a mis-shaped, corrupt or missing policy file stops an
// agent with exit 2 and a one-line message naming the file. Domain ids 70..74.
#include <gtest/gtest.h>

#include <fstream>

#include "agents/learning/state_space.hpp"
#include "agents/node/policy_file.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfig = kModeConfigs / "sim_local.pbtxt";

std::vector<std::string> Overrides(int domain, const std::string& out,
                                   std::vector<std::string> more = {}) {
  more.insert(more.begin(),
              {"runtime.domain_id=" + std::to_string(domain), "episode.iterations=100",
               "episode.episodes=2", "run.out_dir=\"" + out + "\""});
  return more;
}

// Everything an evaluation run shows on the bus.
struct EvalRun {
  std::map<std::uint32_t, wire::EpisodeRecord> records;
  std::map<std::pair<std::int32_t, std::uint32_t>, wire::QTable> tables;  // (agent, episode)
  std::vector<wire::Action> actions;
  std::map<std::tuple<std::int32_t, std::uint32_t, std::uint32_t>, wire::Pose> poses;
  std::string log;
};

EvalRun RunDeployment(const fs::path& dir, const std::vector<std::string>& overrides) {
  ModeObserver obs(kConfig, overrides);
  Collector collector(obs.participant);
  dds::Reader<wire::QTable> tables(obs.participant, dds::kQTableTopic, DeepHistory());
  dds::Reader<wire::Action> actions(obs.participant, dds::kActionTopic, DeepHistory());
  dds::Reader<wire::Pose> poses(obs.participant, dds::kPoseTopic, DeepHistory());
  EvalRun run;
  auto poll = [&] {
    collector.Poll();
    for (auto& s : tables.Take()) {
      if (s.info.valid) run.tables[{s.data.agent_id, s.data.episode}] = s.data;
    }
    for (auto& s : actions.Take()) {
      if (s.info.valid) run.actions.push_back(s.data);
    }
    for (auto& s : poses.Take()) {
      if (s.info.valid) run.poses[{s.data.entity_id, s.data.episode, s.data.frame}] = s.data;
    }
  };
  Process launch(NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log", dir);
  const bool complete = dds::internal::PollUntil(
      [&] {
        poll();
        return collector.collected().Complete(2, 3);
      },
      dds::In(90s), 2ms);
  EXPECT_TRUE(complete) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  poll();
  run.records = collector.collected().records;
  run.log = launch.Log();
  if (complete) {
    for (const auto& [key, m] : collector.collected().merged) {
      if (key.second == 2) run.tables[{key.first, 1000}].values = m.values;  // last merged
    }
  }
  return run;
}

struct Metrics {
  bool arrived;
  std::uint32_t arrival, iterations;
  double distance;
  std::vector<wire::AgentScore> scores;
  bool operator==(const Metrics&) const = default;
};
std::map<std::uint32_t, Metrics> MetricsOf(const EvalRun& r) {
  std::map<std::uint32_t, Metrics> m;
  for (const auto& [e, rec] : r.records) {
    m[e] = {rec.arrived, rec.arrival_frame, rec.iterations, rec.mean_insect_goal_distance_mm,
            rec.scores};
  }
  return m;
}

TEST(Evaluation, SavedPolicyIsPlayedGreedilyAndReproducibly) {
  const auto dir = TestDir("evaluation");
  // Training: the agents write their final tables.
  const EvalRun train = RunDeployment(dir, Overrides(70, "out/train"));
  ASSERT_EQ(train.records.size(), 2u);
  const auto cfg = config::LoadConfig(kConfig, Overrides(70, "out/train"));
  const agents::StateSpace space(cfg.config.learning().state(),
                                 cfg.config.world().robot().body_radius_mm(),
                                 cfg.config.world().insect().body_radius_mm());
  const std::uint32_t n_actions = cfg.config.learning().actions().include_stay() ? 9 : 8;
  std::map<std::int32_t, agents::QTable> policy;
  for (std::int32_t id = 1; id <= 3; ++id) {
    const fs::path file = dir / "out" / "train" / ("policy_agent" + std::to_string(id) + ".pb");
    policy.emplace(id, agents::LoadPolicy(file, space.size(), n_actions));
    const auto& merged = train.tables.at({id, 1000}).values;
    const auto& values = policy.at(id).values();
    EXPECT_EQ(std::vector<double>(values.data(), values.data() + values.size()), merged)
        << "agent " << id << ": the saved policy is not the last merged table";
  }

  // The in-process runner writes the same files, byte for byte.
  auto inproc_argv = NodeArgv("brids_inprocess", kConfig, Overrides(70, "out/inproc"));
  inproc_argv.push_back("--quiet");
  Process inproc(inproc_argv, dir / "inproc.log", dir);
  ASSERT_EQ(ExitCode(inproc.Wait(dds::In(60s))), 0) << inproc.Log();
  for (int id = 1; id <= 3; ++id) {
    const std::string name = "policy_agent" + std::to_string(id) + ".pb";
    EXPECT_EQ(ReadFile(dir / "out" / "inproc" / name), ReadFile(dir / "out" / "train" / name))
        << name;
  }

  const std::string pattern = (dir / "out" / "train" / "policy_agent{agent}.pb").string();
  const std::string eval_set = "learning.evaluation.policy_file=\"" + pattern + "\"";
  const EvalRun a = RunDeployment(dir, Overrides(71, "out/eval_a", {eval_set}));
  const EvalRun b = RunDeployment(dir, Overrides(72, "out/eval_b", {eval_set}));
  ASSERT_EQ(a.records.size(), 2u);
  EXPECT_EQ(MetricsOf(a), MetricsOf(b)) << "two evaluation runs with one seed differ";
  EXPECT_NE(MetricsOf(a), MetricsOf(train));
  EXPECT_EQ(Count(a.log, "evaluation mode: greedy on"), 3u) << a.log;

  for (const EvalRun* run : {&a, &b}) {
    // The published tables are the loaded ones, every episode (no learning, no merge).
    for (std::int32_t id = 1; id <= 3; ++id) {
      const auto& values = policy.at(id).values();
      const auto& visits = policy.at(id).visit_counts();
      for (std::uint32_t e = 1; e <= 2; ++e) {
        const wire::QTable& t = run->tables.at({id, e});
        EXPECT_EQ(t.values, std::vector<double>(values.data(), values.data() + values.size()))
            << "agent " << id << " episode " << e;
        EXPECT_EQ(t.visits,
                  std::vector<std::uint32_t>(visits.data(), visits.data() + visits.size()))
            << "agent " << id << " episode " << e;
      }
    }
    // Every action is greedy in the state of the poses it was chosen on.
    std::size_t checked = 0;
    const Vec2 goal(cfg.config.world().goal().x_mm(), cfg.config.world().goal().y_mm());
    for (const wire::Action& act : run->actions) {
      const auto robot = run->poses.find({act.agent_id, act.episode, act.frame});
      const auto insect = run->poses.find({wire::kInsectEntityId, act.episode, act.frame});
      // A keep-last-1 writer may replace a sample before this reader has it: skip those.
      if (robot == run->poses.end() || insect == run->poses.end()) continue;
      const std::uint32_t s = space.Encode({Vec2(robot->second.x_mm, robot->second.y_mm),
                                            Vec2(insect->second.x_mm, insect->second.y_mm), goal});
      const agents::QTable& q = policy.at(act.agent_id);
      ASSERT_GE(act.action_index, 0);
      EXPECT_EQ(q.at(s, static_cast<std::uint32_t>(act.action_index)), q.MaxValue(s))
          << "agent " << act.agent_id << " episode " << act.episode << " frame " << act.frame
          << ": action " << act.action_index << " is not greedy";
      ++checked;
    }
    // Of the 2 episodes x 100 frames x 3 agents decisions, most are seen with their poses.
    EXPECT_GE(checked, 300u);
    EXPECT_LE(checked, 600u);
    std::printf("greedy check: %zu of 600 decisions observed with their poses\n", checked);
  }
  // Evaluation runs leave the policies they read untouched and write none of their own.
  EXPECT_FALSE(fs::exists(dir / "out" / "eval_a" / "policy_agent1.pb"));
}

void ExpectRejected(const fs::path& dir, const std::string& name, const fs::path& policy,
                    std::vector<std::string> overrides, const std::string& why) {
  auto argv = NodeArgv("brids_agent", kConfig, overrides);
  argv.insert(argv.end(), {"--agent-id", "1", "--policy", policy.string()});
  Process agent(argv, dir / (name + ".log"), dir);
  EXPECT_EQ(ExitCode(agent.Wait(dds::In(30s))), 2) << agent.Log();
  const std::string log = agent.Log();
  std::string line;
  for (std::istringstream in(log); std::getline(in, line);) {
    if (line.find(" error ") != std::string::npos) break;
  }
  EXPECT_NE(line.find(policy.string() + ": policy: "), std::string::npos) << log;
  EXPECT_NE(line.find(why), std::string::npos) << log;
}

TEST(Evaluation, BadPolicyFilesStopTheAgentWithExit2NamingTheFile) {
  const auto dir = TestDir("evaluation_bad");
  const agents::QTable table(640, 8, 0.5);
  const fs::path good = dir / "policy.pb";
  agents::SavePolicy(good, table, {});
  // A 9-action deployment: the 640 x 8 table does not fit.
  ExpectRejected(dir, "shape", good, {"runtime.domain_id=73", "learning.actions.include_stay=true"},
                 "does not match the configured 640 states x 9 actions");
  const fs::path corrupt = dir / "corrupt.pb";
  std::ofstream(corrupt, std::ios::binary) << std::string("\xff\xff\x01 not a policy {", 20);
  ExpectRejected(dir, "corrupt", corrupt, {"runtime.domain_id=73"}, "not a brids.record.Policy");
  ExpectRejected(dir, "missing", dir / "missing.pb", {"runtime.domain_id=73"}, "cannot open");
  // The good file in the right deployment loads (the agent then runs until stopped).
  auto argv = NodeArgv("brids_agent", kConfig, {"runtime.domain_id=73"});
  argv.insert(argv.end(), {"--agent-id", "1", "--policy", good.string()});
  Process agent(argv, dir / "good.log", dir);
  ASSERT_TRUE(agent.WaitForLog("evaluation mode: greedy on " + good.string(), dds::In(30s)))
      << agent.Log();
  EXPECT_EQ(agent.Stop(dds::In(20s)), 0) << agent.Log();
}

}  // namespace
}  // namespace brids::lockstep
