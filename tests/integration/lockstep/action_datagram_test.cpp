// One action datagram per agent process and frame: a brids_agent process hosting 3 learners
// sends the simulator the 3 actions of a lockstep frame in ONE datagram (agents/node/
// action_batch.hpp), where one writer per learner made it 3. Counted outside the code under
// test: the simulator runs with an LD_PRELOAD library (rtps_datagram_log.c, the RTPS wire format
// only) that logs every datagram it receives with the writers of the samples it carried, and
// the topic of each writer from the discovery announcements it received. The run still equals
// the in-process run. Domain 184.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// Sets an environment variable for the processes this test starts, and unsets it after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() { unsetenv(name_); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
};

// What the datagram log of one process says about the samples of one topic.
struct TopicDatagrams {
  std::size_t writers = 0;      // writers of the topic announced to the process
  std::size_t datagrams = 0;    // datagrams carrying at least one of their samples
  std::size_t samples = 0;      // their samples (DATA / DATA_FRAG submessages)
  std::map<std::size_t, std::size_t> by_count;  // samples per datagram -> datagrams
};

TopicDatagrams Count(const fs::path& log, const std::string& topic) {
  std::ifstream in(log);
  std::set<std::string> writers;
  std::vector<std::vector<std::string>> datagrams;
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    if (kind == "P") {
      std::string guid, name;
      words >> guid >> name;
      if (name == topic) writers.insert(guid);
    } else if (kind == "D") {
      std::size_t n = 0;
      words >> n;
      datagrams.emplace_back();
      for (std::string guid; words >> guid;) datagrams.back().push_back(guid);
    }
  }
  TopicDatagrams out;
  out.writers = writers.size();
  for (const auto& d : datagrams) {
    std::size_t n = 0;
    for (const auto& guid : d) n += writers.count(guid);
    if (n == 0) continue;
    ++out.datagrams;
    out.samples += n;
    ++out.by_count[n];
  }
  return out;
}

TEST(ActionDatagrams, AProcessOfThreeLearnersSendsAFramesActionsInOneDatagram) {
  constexpr std::uint32_t kEpisodes = 2, kIterations = 150;
  const fs::path config = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";
  const auto dir = TestDir("action_datagrams");
  const fs::path logs = dir / "rtps";
  fs::create_directories(logs);
  const std::vector<std::string> overrides{
      "runtime.domain_id=184",
      "runtime.launch.node={kind: \"simulator\" essential: true},{kind: \"agent\" agent_ids: "
      "\"1-3\"},{kind: \"coordinator\" essential: true exit_ends_run: true}",
      "episode.agents=3",
      "episode.episodes=" + std::to_string(kEpisodes),
      "episode.iterations=" + std::to_string(kIterations),
      "runtime.delivery=LISTENER",
      "run.out_dir=\"" + (dir / "out").string() + "\""};
  LaunchedRun run;
  {
    const ScopedEnv preload("LD_PRELOAD", BRIDS_RTPS_LOG_LIBRARY);
    const ScopedEnv out("BRIDS_RTPS_LOG_DIR", logs.string());
    run = RunLaunched(config, overrides, dir, kEpisodes, 3, 120s);
  }
  ASSERT_TRUE(run.complete) << run.log;
  EXPECT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(CompareWithInProcess(run.collected, config, overrides), "");

  fs::path simulator;
  for (const auto& e : fs::directory_iterator(logs)) {
    if (e.path().filename().string().rfind("brids_simulator.", 0) == 0) simulator = e.path();
  }
  ASSERT_FALSE(simulator.empty()) << "no datagram log of the simulator in " << logs;
  const TopicDatagrams actions = Count(simulator, "brids/action");
  std::ostringstream seen;
  for (const auto& [n, d] : actions.by_count) seen << " " << d << " datagrams of " << n << ";";
  const std::string what = std::to_string(actions.samples) + " action samples in " +
                           std::to_string(actions.datagrams) + " datagrams from " +
                           std::to_string(actions.writers) + " writers:" + seen.str();
  std::cout << "simulator received " << what << "\n";
  // Every learner acts on every frame but the final one of each episode.
  ASSERT_GE(actions.samples, 3u * kEpisodes * kIterations) << what;
  // The frames whose actions all came in the listener (all but the run's first and a few
  // handed off) arrive as one datagram of three.
  const std::size_t together = actions.by_count.count(3) ? 3 * actions.by_count.at(3) : 0;
  EXPECT_GE(together * 10, actions.samples * 9) << what;
  EXPECT_LE(actions.datagrams * 10, actions.samples * 4) << what;
}

}  // namespace
}  // namespace brids::lockstep
