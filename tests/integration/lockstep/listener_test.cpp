// Listener delivery (runtime.delivery LISTENER): the agents decide and write their actions, the
// simulator steps the world and writes the next frame, inside Cyclone's on_data_available on
// its receive thread. A distributed run gets exactly the in-process numbers with one learner per
// process and with learners hosted three per process; and the listener path is the one taken:
// every node logs per episode how many of its actions (agents) or frames (simulator) it handled
// inside the listener and on which thread, and most must have been (a node that kept waking its
// main thread logs none, or 0). Real processes on loopback, observed from this process as a DDS
// participant. Domain ids 1..4.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <sstream>
#include <thread>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"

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

// What a listener writes must never wait: with a reader that stopped acknowledging (its process
// SIGSTOPped), a keep-last writer of the nodes' per-frame QoS (brids/frame) writes 20 000 frames
// at once, where a keep-all one, otherwise alike, blocks (Cyclone throttles it above its WHC's
// high-water mark until the reliability's max_blocking_time, 1 s) and times out.
TEST(ListenerDelivery, AKeepLastWriterDoesNotWaitForAReaderThatStoppedAcknowledging) {
  const auto dir = TestDir("listener_no_throttle");
  const std::vector<std::string> overrides{"runtime.domain_id=3"};
  const config::LoadedConfig cfg = config::LoadConfig(kConfig, overrides);
  dds::Domain domain(3, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "no-throttle-test");
  dds::Writer<wire::Frame> keep_last(participant, dds::kFrameTopic);
  ASSERT_TRUE(keep_last.NeverThrottles());
  dds::Qos keep_all_qos = dds::MakeQos(dds::QosProfile::kFrame, {});
  dds_qset_history(keep_all_qos.get(), DDS_HISTORY_KEEP_ALL, 0);
  dds::internal::OwnedHandle topic(dds::internal::CreateTopic(
      participant.handle(), dds::WireTraits<wire::Frame>::Descriptor(), dds::kFrameTopic.name,
      dds::QosProfile::kFrame, {}));
  dds::internal::OwnedHandle keep_all(
      dds_create_writer(participant.handle(), topic.handle(), keep_all_qos.get(), nullptr));
  ASSERT_GT(keep_all.handle(), 0);
  ASSERT_FALSE(dds::internal::KeepsLast(keep_all.handle()));
  Process reader(NodeArgv("brids_lockstep_collector", kConfig, overrides,
                          {"--observe", "--out", (dir / "collected.txt").string(), "--timeout-s",
                           "60"}),
                 dir / "collector.log", dir);
  ASSERT_TRUE(keep_last.WaitForReaders(1, dds::In(20s))) << reader.Log();
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        dds_publication_matched_status_t m{};
        dds_get_publication_matched_status(keep_all.handle(), &m);
        return m.current_count >= 1;
      },
      dds::In(20s), 5ms));
  std::this_thread::sleep_for(200ms);  // the reader's side of the matches
  ASSERT_EQ(::kill(reader.pid(), SIGSTOP), 0);
  wire::Frame f;
  f.episode = 1;
  const auto start = dds::Clock::now();
  for (std::uint32_t n = 0; n < 20000; ++n) {
    f.number = n;
    keep_last.Write(f);  // throws on DDS_RETCODE_TIMEOUT
  }
  const double keep_last_s = std::chrono::duration<double>(dds::Clock::now() - start).count();
  EXPECT_LT(keep_last_s, 5.0);
  brids_wire_Frame c{};
  dds_return_t rc = DDS_RETCODE_OK;
  double longest_s = 0;
  for (std::uint32_t n = 0; n < 20000 && rc == DDS_RETCODE_OK; ++n) {
    c.number = n;
    const auto t = dds::Clock::now();
    rc = dds_write(keep_all.handle(), &c);
    longest_s = std::max(longest_s, std::chrono::duration<double>(dds::Clock::now() - t).count());
  }
  ::kill(reader.pid(), SIGCONT);
  // The keep-all writer was held (about max_blocking_time) and gave up: what the keep-last one
  // never is.
  EXPECT_EQ(rc, DDS_RETCODE_TIMEOUT) << "longest write " << longest_s << " s";
  EXPECT_GE(longest_s, 0.5);
  std::printf("20000 frames to a stopped reader: keep-last %.3f s; keep-all held %.2f s, %s\n",
              keep_last_s, longest_s, dds_strretcode(rc));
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
