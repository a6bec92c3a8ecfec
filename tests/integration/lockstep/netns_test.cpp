// Across machines for real: machine A (simulator, coordinator) in one network namespace,
// machine B (the agents) in another, joined by a veth pair with addresses of this test's own
// in 10.231.0.0/16, so discovery and data cross a real interface with unicast peers. Needs
// root (ip netns); skips otherwise. Also with learners hosted three per process on each machine.
// Domain id 104 (inside the namespaces only).
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <fstream>

#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kBin = fs::path(BRIDS_BINARY_DIR) / "bin";
const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "two_machine_sim.pbtxt";

// Runs a short command to completion; its exit code (-1 on timeout).
int RunCommand(const std::vector<std::string>& argv, const fs::path& dir) {
  Process p(argv, dir / "commands.log", dir);
  return ExitCode(p.Wait(dds::In(20s)));
}

// Two namespaces and a veth pair between them; deleted (with the pair) on destruction.
class NamespacePair {
 public:
  NamespacePair(const std::string& tag, int subnet, const fs::path& dir)
      : a_("brids-a-" + tag), b_("brids-b-" + tag), dir_(dir) {
    address_a_ = "10.231." + std::to_string(subnet) + ".1";
    address_b_ = "10.231." + std::to_string(subnet) + ".2";
    const std::string va = "bva" + tag;
    const std::string vb = "bvb" + tag;
    veth_b_ = vb;
    Remove();
    const std::vector<std::vector<std::string>> setup{
        {"ip", "netns", "add", a_},
        {"ip", "netns", "add", b_},
        {"ip", "link", "add", va, "type", "veth", "peer", "name", vb},
        {"ip", "link", "set", va, "netns", a_},
        {"ip", "link", "set", vb, "netns", b_},
        {"ip", "-n", a_, "addr", "add", address_a_ + "/24", "dev", va},
        {"ip", "-n", b_, "addr", "add", address_b_ + "/24", "dev", vb},
        {"ip", "-n", a_, "link", "set", va, "up"},
        {"ip", "-n", b_, "link", "set", vb, "up"},
        {"ip", "-n", a_, "link", "set", "lo", "up"},
        {"ip", "-n", b_, "link", "set", "lo", "up"},
    };
    for (const auto& cmd : setup) {
      if (RunCommand(cmd, dir_) != 0) {
        std::string line;
        for (const auto& w : cmd) line += w + " ";
        error_ = "'" + line + "' failed";
        return;
      }
    }
  }
  ~NamespacePair() { Remove(); }
  NamespacePair(const NamespacePair&) = delete;
  NamespacePair& operator=(const NamespacePair&) = delete;

  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] const std::string& a() const { return a_; }
  [[nodiscard]] const std::string& b() const { return b_; }
  [[nodiscard]] const std::string& address_a() const { return address_a_; }
  [[nodiscard]] const std::string& address_b() const { return address_b_; }
  // Bytes received on B's end of the pair.
  [[nodiscard]] long long ReceivedByB() const {
    const fs::path out = dir_ / "rx_bytes.txt";
    Process p(
        {"ip", "netns", "exec", b_, "cat", "/sys/class/net/" + veth_b_ + "/statistics/rx_bytes"},
        out, dir_);
    if (ExitCode(p.Wait(dds::In(20s))) != 0) return -1;
    long long n = -1;
    std::ifstream(out) >> n;
    return n;
  }

 private:
  void Remove() {
    RunCommand({"ip", "netns", "del", a_}, dir_);  // deleting a namespace deletes its veth end
    RunCommand({"ip", "netns", "del", b_}, dir_);
  }
  std::string a_, b_, address_a_, address_b_, veth_b_, error_;
  fs::path dir_;
};

// The argv of 'program' on one machine of 'ns' ('on_a': A, else B): the config, 'common' and the
// machine's interface, then 'extra' and that machine's own 'sets'.
std::vector<std::string> OnMachine(const NamespacePair& ns, bool on_a, const std::string& program,
                                   const std::vector<std::string>& common,
                                   const std::vector<std::string>& extra,
                                   const std::vector<std::string>& sets = {}) {
  std::vector<std::string> argv{
      "ip",       "netns",         "exec", on_a ? ns.a() : ns.b(), (kBin / program).string(),
      "--config", kConfig.string()};
  std::vector<std::string> all = common;
  all.push_back("runtime.network.interface=" + (on_a ? ns.address_a() : ns.address_b()));
  all.insert(all.end(), sets.begin(), sets.end());
  for (const auto& s : all) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

// The settings of a run across 'ns' with unicast peers: domain 104 (namespaces have their own
// network stacks, so this cannot meet a test on the host's loopback).
std::vector<std::string> AcrossPair(const NamespacePair& ns, int iterations, int episodes) {
  return {"runtime.domain_id=104", "episode.iterations=" + std::to_string(iterations),
          "episode.episodes=" + std::to_string(episodes),
          "runtime.network.peers=\"" + ns.address_a() + "\",\"" + ns.address_b() + "\""};
}

TEST(AcrossNamespaces, TwoMachinesOverAVethPairMatchTheInProcessRun) {
  if (geteuid() != 0) GTEST_SKIP() << "not root: creating network namespaces (ip netns) needs root";
  const auto dir = TestDir("netns");
  const std::string tag = std::to_string(getpid() % 100000);
  NamespacePair ns(tag, 20 + getpid() % 200, dir);
  if (!ns.error().empty()) GTEST_SKIP() << "network namespaces unavailable: " << ns.error();

  const auto common = AcrossPair(ns, 200, 3);
  const fs::path result = dir / "collected.txt";
  Process collector(OnMachine(ns, true, "brids_lockstep_collector", common,
                              {"--out", result.string(), "--timeout-s", "100"}),
                    dir / "collector.log", dir);
  Process machine_a(
      OnMachine(ns, true, "brids_launch", common, {"--only", "simulator,coordinator"}),
      dir / "a.log", dir);
  Process machine_b(OnMachine(ns, false, "brids_launch", common, {"--only", "agent"}),
                    dir / "b.log", dir);
  ASSERT_EQ(ExitCode(collector.Wait(dds::In(110s))), 0)
      << collector.Log() << machine_a.Log() << machine_b.Log();
  EXPECT_EQ(ExitCode(machine_a.Wait(dds::In(30s))), 0) << machine_a.Log();
  EXPECT_EQ(machine_b.Stop(dds::In(20s)), 128 + SIGTERM) << machine_b.Log();
  // Merged tables alone (640 x 8 doubles per agent and episode) cross the pair: > 100 kB.
  const long long received = ns.ReceivedByB();
  std::printf("machine B received %lld bytes over %s\n", received, "the veth pair");
  EXPECT_GT(received, 100000);

  EXPECT_EQ(CompareWithInProcess(Deserialize(ReadFile(result)), kConfig, common), "");
}

// Several learners per process across machines: 6 agents, learners 1-3 hosted by one process on
// machine A (beside the simulator and the coordinator) and 4-6 by one process on machine B, each
// learner its own participant; exactly the in-process numbers.
TEST(AcrossNamespaces, LearnersThreePerProcessOnTwoMachinesMatchTheInProcessRun) {
  if (geteuid() != 0) GTEST_SKIP() << "not root: creating network namespaces (ip netns) needs root";
  const auto dir = TestDir("netns_multi_learner");
  const std::string tag = "m" + std::to_string(getpid() % 10000);
  NamespacePair ns(tag, 20 + (getpid() + 100) % 200, dir);
  if (!ns.error().empty()) GTEST_SKIP() << "network namespaces unavailable: " << ns.error();

  auto common = AcrossPair(ns, 150, 3);
  common.push_back("episode.agents=6");
  const fs::path result = dir / "collected.txt";
  Process collector(OnMachine(ns, true, "brids_lockstep_collector", common,
                              {"--out", result.string(), "--timeout-s", "100"}),
                    dir / "collector.log", dir);
  Process machine_a(OnMachine(ns, true, "brids_launch", common, {},
                              {"runtime.launch.node={kind: \"simulator\" essential: true},"
                               "{kind: \"agent\" agent_ids: \"1-3\"},"
                               "{kind: \"coordinator\" essential: true exit_ends_run: true}"}),
                    dir / "a.log", dir);
  Process machine_b(OnMachine(ns, false, "brids_launch", common, {},
                              {"runtime.launch.node={kind: \"agent\" agent_ids: \"4-6\"}"}),
                    dir / "b.log", dir);
  ASSERT_EQ(ExitCode(collector.Wait(dds::In(110s))), 0)
      << collector.Log() << machine_a.Log() << machine_b.Log();
  EXPECT_EQ(ExitCode(machine_a.Wait(dds::In(30s))), 0) << machine_a.Log();
  EXPECT_EQ(machine_b.Stop(dds::In(20s)), 128 + SIGTERM) << machine_b.Log();
  EXPECT_NE(machine_a.Log().find("hosting 3 learners"), std::string::npos) << machine_a.Log();
  EXPECT_NE(machine_b.Log().find("hosting 3 learners"), std::string::npos) << machine_b.Log();
  const Collected got = Deserialize(ReadFile(result));
  EXPECT_TRUE(got.Complete(3, 6));
  for (const auto& [episode, r] : got.records) {
    EXPECT_EQ(r.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3, 4, 5, 6})) << episode;
  }
  EXPECT_EQ(CompareWithInProcess(got, kConfig, common), "");
}

}  // namespace
}  // namespace brids::lockstep
