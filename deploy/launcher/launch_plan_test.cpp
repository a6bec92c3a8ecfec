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

TEST(BuildPlan, EmptyLaunchListIsAnError) {
  const auto loaded = config::ParseConfig("", "t.pbtxt");
  EXPECT_THROW(BuildPlan(loaded.config, {"c.pbtxt", {}, "/bin", {}}), PlanError);
}

}  // namespace
}  // namespace brids::launcher
