#include "agents/node/policy_file.hpp"

#include <gtest/gtest.h>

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

TEST(PolicyFile, PathPatternNamesTheAgent) {
  EXPECT_EQ(PolicyPathFor("out/policy_agent{agent}.pb", 3), "out/policy_agent3.pb");
  EXPECT_EQ(PolicyPathFor("shared.pb", 3), "shared.pb");
  EXPECT_EQ(PolicyPathFor("{agent}/{agent}", 12), "12/12");
}

}  // namespace
}  // namespace brids::agents
