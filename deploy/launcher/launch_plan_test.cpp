#include "deploy/launcher/launch_plan.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "idl/config/config_loader.hpp"

namespace brids::launcher {
namespace {

const char* kConfig = R"(
episode { agents: 3 }
runtime { launch {
  node { kind: "simulator" essential: true }
  node { kind: "coordinator" essential: true exit_ends_run: true }
  node { kind: "agent" restart { mode: ON_FAILURE max_restarts: 2 } args: "--verbose" }
} }
)";

std::vector<ChildSpec> Plan(std::vector<std::string> only = {},
                            std::vector<std::string> overrides = {}) {
  const auto loaded = config::ParseConfig(kConfig, "test.pbtxt");
  return BuildPlan(loaded.config, {"/cfg/run.pbtxt", std::move(overrides), "/opt/bin", only});
}

std::vector<std::string> Labels(const std::vector<ChildSpec>& plan) {
  std::vector<std::string> out;
  for (const auto& c : plan) out.push_back(c.label);
  return out;
}

bool Contains(const std::vector<std::string>& argv, const std::string& a, const std::string& b) {
  for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
    if (argv[i] == a && argv[i + 1] == b) return true;
  }
  return false;
}

TEST(BuildPlan, AgentsGetIdsFromEpisodeAgentsAndEveryNodeTheConfig) {
  const auto plan = Plan({}, {"run.seed=7", "episode.episodes=2"});
  EXPECT_EQ(Labels(plan), (std::vector<std::string>{"simulator", "coordinator", "agent:1",
                                                    "agent:2", "agent:3"}));
  const auto& agent2 = plan[3];
  EXPECT_EQ(agent2.argv[0], "/opt/bin/brids_agent");
  EXPECT_TRUE(Contains(agent2.argv, "--config", "/cfg/run.pbtxt"));
  EXPECT_TRUE(Contains(agent2.argv, "--agent-id", "2"));
  EXPECT_TRUE(Contains(agent2.argv, "--set", "run.seed=7"));
  EXPECT_TRUE(Contains(agent2.argv, "--set", "episode.episodes=2"));
  EXPECT_EQ(agent2.argv.back(), "--verbose");
  EXPECT_EQ(agent2.restart.mode(), config::RestartPolicy::ON_FAILURE);
  EXPECT_EQ(agent2.restart.max_restarts(), 2u);
  EXPECT_EQ(agent2.needed_group, "agent");
  EXPECT_EQ(plan[0].needed_group, "");
  EXPECT_TRUE(plan[1].exit_ends_run);
  EXPECT_TRUE(plan[0].essential);
  EXPECT_FALSE(Contains(plan[0].argv, "--agent-id", "1"));
  // Start order (supervisor.hpp): the simulator and the agents are the frame's path and say
  // when they are up; the coordinator starts after them.
  EXPECT_EQ(plan[0].up_line, "up: domain");
  EXPECT_EQ(agent2.up_line, "up: domain");
  EXPECT_FALSE(plan[0].after_frame_path);
  EXPECT_TRUE(plan[1].after_frame_path);
  EXPECT_TRUE(plan[1].up_line.empty());
}

TEST(BuildPlan, OnlySelectsBySingleLabelOrKindList) {
  EXPECT_EQ(Labels(Plan({"agent:2"})), (std::vector<std::string>{"agent:2"}));
  EXPECT_EQ(Labels(Plan({"simulator,coordinator"})),
            (std::vector<std::string>{"simulator", "coordinator"}));
  EXPECT_EQ(Labels(Plan({"agent"})), (std::vector<std::string>{"agent:1", "agent:2", "agent:3"}));
  EXPECT_EQ(Labels(Plan({"agent:3", "simulator"})),
            (std::vector<std::string>{"simulator", "agent:3"}));
}

TEST(BuildPlan, UnknownOnlySelectorIsRejectedByName) {
  try {
    Plan({"agent:9"});
    FAIL() << "agent:9 accepted";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("agent:9"), std::string::npos) << e.what();
  }
}

TEST(BuildPlan, ProgramNodesRunTheirArgsOnly) {
  const auto loaded = config::ParseConfig(
      R"(runtime { launch { node { kind: "helper" program: "sh" args: "-c" args: "exit 0" } } })",
      "t.pbtxt");
  const auto plan = BuildPlan(loaded.config, {"c.pbtxt", {"a.b=1"}, "/bin", {}});
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_EQ(plan[0].argv, (std::vector<std::string>{"sh", "-c", "exit 0"}));
  EXPECT_TRUE(plan[0].up_line.empty()) << "not waited for";
  EXPECT_FALSE(plan[0].after_frame_path) << "not held back";
}

TEST(BuildPlan, EntriesWithFirstIdAreLabelledByIdAndArgsGetTheirId) {
  const auto loaded = config::ParseConfig(R"(runtime { launch {
    node { kind: "epuck_emulator" first_id: 1 args: "--robot-id={id}" args: "--x" args: "300" }
    node { kind: "epuck_emulator" first_id: 2 args: "--robot-id={id}" args: "--x" args: "600" }
    node { kind: "viewer" count: 2 first_id: 7 args: "--snapshots" args: "shots{id}/{id}" }
  } })",
                                          "t.pbtxt");
  const auto plan = BuildPlan(loaded.config, {"c.pbtxt", {}, "/bin", {}});
  EXPECT_EQ(Labels(plan), (std::vector<std::string>{"epuck_emulator:1", "epuck_emulator:2",
                                                    "viewer:7", "viewer:8"}));
  EXPECT_EQ(plan[1].argv[0], "/bin/brids_epuck_emulator");
  EXPECT_TRUE(Contains(plan[1].argv, "--node-name", "epuck_emulator-2"));
  EXPECT_TRUE(Contains(plan[1].argv, "--robot-id=2", "--x"));
  EXPECT_FALSE(Contains(plan[1].argv, "--agent-id", "2"));
  EXPECT_TRUE(Contains(plan[3].argv, "--snapshots", "shots8/8"));
  // Two entries of one kind without ids would share a label.
  const auto twice = config::ParseConfig(
      R"(runtime { launch { node { kind: "epuck_emulator" } node { kind: "epuck_emulator" } } })",
      "t.pbtxt");
  EXPECT_THROW(BuildPlan(twice.config, {"c.pbtxt", {}, "/bin", {}}), PlanError);
}

// An agent_ids entry is one process hosting its learners (brids_agent --agent-ids), labelled
// by its runs of ids; it may share the deployment with one-learner entries of other ids.
TEST(BuildPlan, AgentIdsEntryIsOneProcessHostingItsLearners) {
  const auto loaded = config::ParseConfig(R"(episode { agents: 8 }
runtime { launch {
  node { kind: "simulator" }
  node { kind: "agent" agent_ids: "1-3" restart { mode: ON_FAILURE } }
  node { kind: "agent" agent_ids: "4,6-7" }
  node { kind: "agent" first_id: 5 count: 1 }
  node { kind: "agent" first_id: 8 count: 1 }
} })",
                                          "t.pbtxt");
  const auto plan = BuildPlan(loaded.config, {"c.pbtxt", {}, "/bin", {}});
  EXPECT_EQ(Labels(plan), (std::vector<std::string>{"simulator", "agent:1-3", "agent:4+6-7",
                                                    "agent:5", "agent:8"}));
  EXPECT_TRUE(Contains(plan[1].argv, "--agent-ids", "1-3"));
  EXPECT_TRUE(Contains(plan[1].argv, "--node-name", "agent-1-3"));
  EXPECT_EQ(std::count(plan[1].argv.begin(), plan[1].argv.end(), "--agent-id"), 0);
  EXPECT_EQ(plan[1].restart.mode(), config::RestartPolicy::ON_FAILURE);
  EXPECT_EQ(plan[1].needed_group, "agent");
  EXPECT_TRUE(Contains(plan[2].argv, "--agent-ids", "4,6-7"));
  EXPECT_TRUE(Contains(plan[3].argv, "--agent-id", "5"));
  // --only selects it by kind or by its label.
  EXPECT_EQ(Labels(BuildPlan(loaded.config, {"c.pbtxt", {}, "/bin", {"agent:4+6-7"}})),
            (std::vector<std::string>{"agent:4+6-7"}));
}

TEST(BuildPlan, AgentIdsEntriesAreCheckedWithTheReasonNamed) {
  const auto why = [](const std::string& launch) {
    const auto loaded =
        config::ParseConfig("episode { agents: 4 } runtime { launch { " + launch + " } }", "t");
    try {
      BuildPlan(loaded.config, {"c.pbtxt", {}, "/bin", {}});
    } catch (const PlanError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(
      why(R"(node { kind: "agent" agent_ids: "1-2" } node { kind: "agent" agent_ids: "2-4" })"),
      "runtime.launch.node[1]: agent 2 of agent:2-4 is hosted by agent:1-2 already.");
  EXPECT_EQ(why(R"(node { kind: "agent" agent_ids: "3-4" } node { kind: "agent" })"),
            "runtime.launch.node[1]: agent 3 of agent:3 is hosted by agent:3-4 already.");
  EXPECT_EQ(why(R"(node { kind: "agent" agent_ids: "1-5" })"),
            "runtime.launch.node[0] agent_ids \"1-5\": agent 5 is not in this deployment "
            "(agents 1..4).");
  EXPECT_EQ(why(R"(node { kind: "agent" agent_ids: "1,a" })"),
            "runtime.launch.node[0] agent_ids \"1,a\": \"a\" is not an id or a range of ids "
            "(write ids and ranges such as 1-50 or 1,3,5-7).");
  EXPECT_EQ(why(R"(node { kind: "viewer" agent_ids: "1" })"),
            "runtime.launch.node[0]: agent_ids is for kind \"agent\" only, not \"viewer\".");
  EXPECT_EQ(why(R"(node { kind: "agent" agent_ids: "1-2" count: 2 })"),
            "runtime.launch.node[0]: agent_ids names the learners of one process; leave count "
            "and first_id unset.");
}

TEST(BuildPlan, EmptyLaunchListIsAnError) {
  const auto loaded = config::ParseConfig("", "t.pbtxt");
  EXPECT_THROW(BuildPlan(loaded.config, {"c.pbtxt", {}, "/bin", {}}), PlanError);
}

}  // namespace
}  // namespace brids::launcher
