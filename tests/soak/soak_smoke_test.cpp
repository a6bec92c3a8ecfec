// The soak tool end to end, briefly (domain 230): tests/soak/soak.sh runs brids_soak for 20 s
// with 3 agents at 50 Hz; its report must be there and consistent. No performance thresholds:
// the soak's figures are measurements, not pass/fail.
#include <gtest/gtest.h>

#include <map>
#include <sstream>
#include <string>

#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;

// The key=value pairs of the report's "SOAK ..." lines: run-wide keys in 'run', those of a
// "SOAK node=KIND ..." line under nodes[KIND].
struct Report {
  std::map<std::string, double> run;
  std::map<std::string, std::map<std::string, double>> nodes;

  explicit Report(const std::string& log) {
    std::istringstream in(log);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("SOAK ", 0) != 0) continue;
      std::map<std::string, std::string> kv;
      std::istringstream words(line.substr(5));
      for (std::string word; words >> word;) {
        const auto eq = word.find('=');
        if (eq != std::string::npos) kv[word.substr(0, eq)] = word.substr(eq + 1);
      }
      const auto node = kv.find("node");
      auto& into = node == kv.end() ? run : nodes[node->second];
      for (const auto& [k, v] : kv) {
        if (k != "node") into[k] = std::stod(v);
      }
    }
  }
};

TEST(Soak, ShortRunReportsConsistentFigures) {
  const auto dir = TestDir("soak_smoke");
  const std::string script = std::string(BRIDS_SOURCE_DIR) + "/tests/soak/soak.sh";
  Process soak({script, std::string(BRIDS_BINARY_DIR) + "/bin", "--seconds", "20", "--agents", "3",
                "--episode-s", "4", "--warmup", "5", "--sample-s", "1", "--domain", "230",
                "--work-dir", dir.string()},
               dir / "soak.log", dir);
  const auto status = soak.Wait(dds::In(120s));
  ASSERT_TRUE(status) << "still running after 120 s\n" << soak.Log();
  const std::string log = soak.Log();
  ASSERT_EQ(ExitCode(status), 0) << log;
  EXPECT_NE(log.find("| figure | value |"), std::string::npos) << log;
  const Report r(log);

  EXPECT_EQ(r.run.at("agents"), 3);
  EXPECT_EQ(r.run.at("exited_early"), 0);
  EXPECT_GT(r.run.at("frames"), 0);
  EXPECT_GE(r.run.at("poses"), r.run.at("frames")) << "a frame follows its poses";
  EXPECT_GT(r.run.at("episodes"), 0);
  EXPECT_GE(r.run.at("episodes_started"), r.run.at("episodes"));
  EXPECT_GE(r.run.at("final_frames"), r.run.at("episodes"));
  EXPECT_EQ(r.run.at("agents_acting"), 3);
  for (const char* key : {"pose_latency", "action_latency", "frame_interval"}) {
    const std::string k = key;
    SCOPED_TRACE(k);
    EXPECT_GT(r.run.at(k + "_count"), 0);
    EXPECT_LE(r.run.at(k + "_p50_ms"), r.run.at(k + "_p90_ms"));
    EXPECT_LE(r.run.at(k + "_p90_ms"), r.run.at(k + "_p99_ms"));
    EXPECT_LE(r.run.at(k + "_p99_ms"), r.run.at(k + "_max_ms"));
  }
  // Every node kind sampled, the simulator and coordinator once, an agent process per agent.
  const std::map<std::string, double> processes{
      {"simulator", 1}, {"coordinator", 1}, {"agent", 3}, {"launch", 1}, {"observer", 1}};
  for (const auto& [kind, count] : processes) {
    SCOPED_TRACE(kind);
    ASSERT_TRUE(r.nodes.count(kind)) << log;
    const auto& n = r.nodes.at(kind);
    EXPECT_EQ(n.at("processes"), count);
    EXPECT_GE(n.at("samples"), 2);
    EXPECT_GT(n.at("rss_start_mib"), 0);
    EXPECT_GT(n.at("rss_end_mib"), 0);
    EXPECT_NEAR(n.at("growth_mib"), n.at("rss_end_mib") - n.at("rss_start_mib"), 0.02);
  }
}

}  // namespace
}  // namespace brids::lockstep
