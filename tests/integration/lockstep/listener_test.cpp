// Listener delivery (runtime.delivery LISTENER): the agents decide and write their actions, the
// simulator steps the world and writes the next frame, inside Cyclone's on_data_available on
// its receive thread. A distributed run gets exactly the in-process numbers with one learner per
// process and with learners hosted three per process; and the listener path is the one taken:
// every node logs per episode how many of its actions (agents) or frames (simulator) it handled
// inside the listener and on which thread, and most must have been (a node that kept waking its
// main thread logs none, or 0). Real processes on loopback, observed from this process as a DDS
// participant. Domain ids 1, 2 and 4.
#include <gtest/gtest.h>

#include <regex>
#include <sstream>

#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";

struct Handled {
  std::uint64_t in_listener = 0, all = 0;
  std::string thread;
};

// Per node (the log's "[name]" of the line) and episode: "<k> of <m> <what> ... (thread <t>)".
std::map<std::pair<std::string, std::uint32_t>, Handled> HandledInListener(
    const std::string& log, const std::string& what) {
  const std::regex line("\\[([a-z]+(?:-[0-9]+)?)\\] episode ([0-9]+): ([0-9]+) of ([0-9]+) " +
                        what + " .*in the listener \\(thread ([^)]*)\\)");
  std::map<std::pair<std::string, std::uint32_t>, Handled> out;
  std::istringstream lines(log);
  for (std::string l; std::getline(lines, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, line)) continue;
    out[{m[1], static_cast<std::uint32_t>(std::stoul(m[2]))}] = {std::stoull(m[3]),
                                                                  std::stoull(m[4]), m[5]};
  }
  return out;
}

// Every agent 1..agents and the simulator handled at least 90 % of each episode's actions /
// frames inside the listener, on a thread of Cyclone's (not the node's main thread, which the
// node runtime does not name).
void ExpectListenerPath(const std::string& log, int agents, std::uint32_t episodes,
                        std::uint32_t iterations) {
  const auto decided = HandledInListener(log, "actions decided");
  const auto stepped = HandledInListener(log, "frames stepped");
  for (std::uint32_t e = 1; e <= episodes; ++e) {
    for (int id = 1; id <= agents; ++id) {
      const auto it = decided.find({"agent-" + std::to_string(id), e});
      ASSERT_NE(it, decided.end()) << "agent " << id << " episode " << e << "\n" << log;
      EXPECT_EQ(it->second.all, iterations) << "agent " << id << " episode " << e;
      EXPECT_GE(it->second.in_listener * 10, it->second.all * 9)
          << "agent " << id << " episode " << e << ": " << it->second.in_listener << " of "
          << it->second.all << " in the listener";
      EXPECT_NE(it->second.thread.rfind("recv", 0), std::string::npos)
          << "agent " << id << ": thread '" << it->second.thread << "'";
    }
    const auto it = stepped.find({"simulator", e});
    ASSERT_NE(it, stepped.end()) << "simulator episode " << e << "\n" << log;
    EXPECT_EQ(it->second.all, iterations) << "simulator episode " << e;
    EXPECT_GE(it->second.in_listener * 10, it->second.all * 9)
        << "simulator episode " << e << ": " << it->second.in_listener << " of "
        << it->second.all;
    EXPECT_NE(it->second.thread.rfind("recv", 0), std::string::npos)
        << "simulator: thread '" << it->second.thread << "'";
  }
}

// The run of 'overrides' (LISTENER delivery), 'agents' x 'episodes' x 'iterations': exactly
// the in-process numbers, and the listener path taken.
void ExpectSameAnswerByListener(const std::string& name, const std::vector<std::string>& overrides,
                                int agents, std::uint32_t episodes, std::uint32_t iterations) {
  const auto dir = TestDir(name);
  auto all = overrides;
  all.insert(all.end(), {"episode.agents=" + std::to_string(agents),
                         "episode.episodes=" + std::to_string(episodes),
                         "episode.iterations=" + std::to_string(iterations),
                         "runtime.delivery=LISTENER",
                         "run.out_dir=\"" + (dir / "out").string() + "\""});
  const LaunchedRun run =
      RunLaunched(kConfig, all, dir, episodes, static_cast<std::uint32_t>(agents), 120s);
  ASSERT_TRUE(run.complete) << run.log;
  EXPECT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(CompareWithInProcess(run.collected, kConfig, all), "");
  ExpectListenerPath(run.log, agents, episodes, iterations);
  EXPECT_EQ(Count(run.log, "rejected"), 0u) << run.log;
  EXPECT_EQ(Count(run.log, "; stopping (exit 1)"), 0u) << run.log;  // no listener threw
}

TEST(ListenerDelivery, DistributedRunEqualsInProcessRun) {
  ExpectSameAnswerByListener("listener_same_answer", {"runtime.domain_id=1"}, 3, 5, 200);
}

TEST(ListenerDelivery, SixLearnersThreePerProcessEqualTheInProcessRun) {
  ExpectSameAnswerByListener(
      "listener_multi_learner",
      {"runtime.domain_id=2",
       "runtime.launch.node={kind: \"simulator\" essential: true},{kind: \"agent\" agent_ids: "
       "\"1-3\"},{kind: \"agent\" agent_ids: \"4-6\"},{kind: \"coordinator\" essential: true "
       "exit_ends_run: true}"},
      6, 3, 150);
}

// WAITSET delivery (the main threads wake on every frame and action) gives the same numbers and
// handles nothing in a listener: no node logs a count of listener-handled actions or frames.
TEST(ListenerDelivery, WaitsetDeliveryEqualsInProcessRunWithoutTheListener) {
  const auto dir = TestDir("listener_waitset");
  const std::vector<std::string> overrides{"runtime.domain_id=4", "episode.iterations=150",
                                           "episode.episodes=3", "runtime.delivery=WAITSET",
                                           "run.out_dir=\"" + (dir / "out").string() + "\""};
  const LaunchedRun run = RunLaunched(kConfig, overrides, dir, 3, 3, 120s);
  ASSERT_TRUE(run.complete) << run.log;
  EXPECT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(CompareWithInProcess(run.collected, kConfig, overrides), "");
  EXPECT_TRUE(HandledInListener(run.log, "actions decided").empty()) << run.log;
  EXPECT_TRUE(HandledInListener(run.log, "frames stepped").empty()) << run.log;
  EXPECT_EQ(Count(run.log, "rejected"), 0u) << run.log;
}

}  // namespace
}  // namespace brids::lockstep
