#include "agents/node/policy_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace brids::agents {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::path(BRIDS_BINARY_DIR) / "test-out" / "policy_file";
  fs::create_directories(dir);
  return dir / name;
}

QTable Sample() {
  QTable t(4, 3);
  QTable::Values v(4, 3);
  QTable::Visits n(4, 3);
  for (int i = 0; i < 12; ++i) {
    v.data()[i] = 0.25 * i - 1.0 / 3.0;
    n.data()[i] = static_cast<std::uint32_t>(i * 7);
  }
  t.SetValues(v);
  t.SetVisits(n);
  return t;
}

void ExpectLoadError(const fs::path& path, std::uint32_t states, std::uint32_t actions,
                     const std::string& why) {
  try {
    LoadPolicy(path, states, actions);
    ADD_FAILURE() << "loaded " << path;
  } catch (const config::ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path.string() + ": policy: ", 0), 0u) << msg;
    EXPECT_NE(msg.find(why), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(PolicyFile, SaveThenLoadGivesTheExactTable) {
  const auto path = Scratch("sub/dir/p.pb");
  fs::remove_all(path.parent_path());
  const QTable t = Sample();
  SavePolicy(path, t,
             {.agent_id = 2,
              .episode = 5,
              .seed = 9,
              .strategy = "equal",
              .config_file = "c",
              .state_frame = "WORLD"});
  const QTable back = LoadPolicy(path, 4, 3);
  EXPECT_EQ(back.values(), t.values());
  EXPECT_EQ(back.visit_counts(), t.visit_counts());
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
}

TEST(PolicyFile, TextFormatIsAccepted) {
  const auto path = Scratch("text.pbtxt");
  std::ofstream(path) << "n_states: 1 n_actions: 2 values: 0.5 values: -1\n";
  const QTable t = LoadPolicy(path, 1, 2);
  EXPECT_EQ(t.at(0, 0), 0.5);
  EXPECT_EQ(t.at(0, 1), -1.0);
  EXPECT_EQ(t.visits(0, 1), 0u);
}

TEST(PolicyFile, BadFilesAreRejectedNamingTheFile) {
  ExpectLoadError(Scratch("missing.pb"), 4, 3, "cannot open");
  const auto path = Scratch("shape.pb");
  SavePolicy(path, Sample(), {});
  ExpectLoadError(path, 640, 8, "does not match the configured 640 states x 8 actions");
  const auto corrupt = Scratch("corrupt.pb");
  std::ofstream(corrupt, std::ios::binary) << std::string("\xff\xff\xff garbage {", 14);
  ExpectLoadError(corrupt, 4, 3, "not a brids.record.Policy");
  const auto short_values = Scratch("short.pbtxt");
  std::ofstream(short_values) << "n_states: 1 n_actions: 2 values: 0.5\n";
  ExpectLoadError(short_values, 1, 2, "values has 1 elements, 2 expected");
  const auto nan = Scratch("nan.pbtxt");
  std::ofstream(nan) << "n_states: 1 n_actions: 2 values: 0.5 values: nan\n";
  ExpectLoadError(nan, 1, 2, "value 1 is not finite");
  const auto version = Scratch("version.pbtxt");
  std::ofstream(version) << "schema_version: 7 n_states: 1 n_actions: 1 values: 0\n";
  ExpectLoadError(version, 1, 1, "schema_version 7");
}

// A checkpoint keeps the learner's replay state (learning.q.replay_memory_episodes,
// replay_sweeps_after_merge): a learner resumed from the file written after episode 2 plays
// episode 3 exactly as the learner that wrote it went on; one given the table alone does not.
TEST(PolicyFile, ACheckpointKeepsTheReplayMemorySoAResumedLearnerGoesOnExactly) {
  const config::LoadedConfig cfg = config::LoadConfig(
      fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt",
      {"learning.q.replay_memory_episodes=2", "learning.q.replay_sweeps=1",
       "learning.q.replay_sweeps_after_merge=1"});
  const Vec2 goal(cfg.config.world().goal().x_mm(), cfg.config.world().goal().y_mm());
  // The insect walks towards the goal, the robot circles it: many states, every episode its own.
  const auto observe = [&](std::uint32_t e, int k) {
    const Vec2 insect(500.0 + 9.0 * k, 550.0 + 4.0 * k + 30.0 * e);
    const double b = 0.9 * k + e;
    return Observation{insect + 90.0 * Vec2(std::cos(b), std::sin(b)), insect, goal};
  };
  const auto play = [&](Learner& l, std::uint32_t e) {
    l.BeginEpisode(e, 100 + e);
    for (int k = 0; k < 40; ++k) l.Act(observe(e, k));
    l.EndEpisode(observe(e, 40), false);
  };
  Learner writer(cfg, 1);
  play(writer, 1);
  play(writer, 2);
  const auto path = Scratch("checkpoint_memory.pb");
  const ReplayMemory saved = writer.replay_memory();
  ASSERT_EQ(saved.episodes.size(), 2u);
  ASSERT_TRUE(saved.replay_after_merge_due);
  SavePolicy(path, writer.table(), ProvenanceOf(cfg, 1, 2), &saved);

  const auto states = writer.states().size();
  const auto actions = writer.actions().size();
  Learner resumed(cfg, 1);
  ReplayMemory memory;
  resumed.mutable_table() = LoadPolicy(path, states, actions, nullptr, &memory);
  ASSERT_EQ(memory.episodes.size(), 2u);
  for (std::size_t e = 0; e < 2; ++e) {
    ASSERT_EQ(memory.episodes[e].size(), saved.episodes[e].size());
    for (std::size_t i = 0; i < saved.episodes[e].size(); ++i) {
      const Transition &a = memory.episodes[e][i], &b = saved.episodes[e][i];
      EXPECT_TRUE(a.state == b.state && a.action == b.action && a.reward == b.reward &&
                  a.next == b.next)
          << "episode " << e << " transition " << i;
    }
  }
  EXPECT_TRUE(memory.replay_after_merge_due);
  resumed.RestoreReplayMemory(std::move(memory));
  Learner table_only(cfg, 1);
  table_only.mutable_table() = LoadPolicy(path, states, actions);

  play(writer, 3);
  play(resumed, 3);
  play(table_only, 3);
  EXPECT_EQ(resumed.table().values(), writer.table().values());
  EXPECT_EQ(resumed.table().visit_counts(), writer.table().visit_counts());
  EXPECT_NE(table_only.table().values(), writer.table().values());  // the memory matters here
}

TEST(PolicyFile, ARememberedTransitionOutsideTheTableIsRefusedNamingIt) {
  const auto path = Scratch("memory_bad.pbtxt");
  const std::string head = "n_states: 2 n_actions: 2 values: 0 values: 0 values: 0 values: 0 ";
  std::ofstream(path) << head
                      << "memory { transitions { state: 1 action: 0 reward: 0.5 next_state: 0 } }"
                      << " memory { transitions { state: 0 action: 1 reward: 1 }"
                      << " transitions { state: 1 action: 2 reward: 1 next_state: 1 } }\n";
  ReplayMemory m;
  try {
    LoadPolicy(path, 2, 2, nullptr, &m);
    ADD_FAILURE() << "loaded " << path;
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ": policy: memory episode 1 transition "
                                         "1: state 1, action 2, next state 1 outside the "
                                         "configured 2 states x 2 actions"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(path) << head << "memory { transitions { state: 1 action: 0 reward: nan } }\n";
  try {
    LoadPolicy(path, 2, 2, nullptr, &m);
    ADD_FAILURE() << "loaded " << path;
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("memory episode 0 transition 0: the reward is not finite"),
              std::string::npos)
        << e.what();
  }
  // A policy without a memory (evaluation files, checkpoints of before) remembers nothing.
  std::ofstream(path) << head << "\n";
  m.episodes.resize(3);
  LoadPolicy(path, 2, 2, nullptr, &m);
  EXPECT_TRUE(m.episodes.empty());
  EXPECT_FALSE(m.replay_after_merge_due);
}

TEST(PolicyFile, PathPatternNamesTheAgent) {
  EXPECT_EQ(PolicyPathFor("out/policy_agent{agent}.pb", 3), "out/policy_agent3.pb");
  EXPECT_EQ(PolicyPathFor("shared.pb", 3), "shared.pb");
  EXPECT_EQ(PolicyPathFor("{agent}/{agent}", 12), "12/12");
}

}  // namespace
}  // namespace brids::agents
