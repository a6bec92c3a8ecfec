// runtime.network.shared_memory over real processes (idl/dds/shared_memory.hpp,
// deploy/launcher/README.md "Shared memory"): what a node does without iceoryx's RouDi, how
// brids_launch starts, watches and stops RouDi, and the refusal of security + shared memory.
// Domain id 183 only; RESOURCE_LOCK iceoryx (one RouDi per machine).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/shared_memory.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace {

using namespace std::chrono_literals;
using brids::lockstep::ExitCode;
using brids::lockstep::Process;
using brids::lockstep::TestDir;
namespace fs = std::filesystem;
namespace dds = brids::dds;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";
const fs::path kBin = fs::path(BRIDS_BINARY_DIR) / "bin";

bool Alive(pid_t pid) { return pid > 0 && kill(pid, 0) == 0; }

// The pid of the launcher's "[launch] shared memory: iceoryx RouDi ready (pid N, ..." line; 0
// if not there.
pid_t RouDiPid(const std::string& log) {
  std::smatch m;
  static const std::regex ready(R"(\[launch\] shared memory: iceoryx RouDi ready \(pid (\d+))");
  return std::regex_search(log, m, ready) ? static_cast<pid_t>(std::stol(m[1])) : 0;
}

// A deployment with shared memory and one helper 'program' (no DDS): the launcher's RouDi
// handling alone.
fs::path HelperConfig(const fs::path& dir, const std::string& program, const std::string& arg) {
  const fs::path file = dir / "shm_helper.pbtxt";
  std::ofstream(file)
      << "runtime {\n  domain_id: 183\n  network { shared_memory: true }\n"
         "  launch {\n    grace_period_s: 2\n    node { kind: \"helper\" program: \""
      << program << "\" args: \"" << arg << "\" }\n  }\n}\n";
  return file;
}

// brids_launch on HelperConfig.
std::vector<std::string> LaunchArgv(const fs::path& dir, const std::string& program,
                                    const std::string& arg) {
  return {(kBin / "brids_launch").string(), "--config", HelperConfig(dir, program, arg).string()};
}

// Once the launcher started its helper (30 s at most): the pid of the RouDi it started (0 if
// none, or the helper never started).
pid_t RouDiOnceHelperStarted(const Process& launch) {
  if (!launch.WaitForLog("helper: started", dds::In(30s))) return 0;
  return RouDiPid(launch.Log());
}

#define SKIP_IF_ROUDI_RUNS()                                                             \
  if (dds::RouDiRunning())                                                               \
  GTEST_SKIP() << "an iceoryx RouDi already runs on this machine (" << dds::kRouDiSocket \
               << "): these cases need to start their own"

// iceoryx 2.0 waits 60 s for a missing RouDi and then aborts the process; the node runtime
// checks first and exits 1 with one line naming the setting.
TEST(SharedMemory, NodeWithoutRouDiFailsFastNamingTheSetting) {
  SKIP_IF_ROUDI_RUNS();
  const auto dir = TestDir("shm_no_roudi");
  const auto start = std::chrono::steady_clock::now();
  Process node(
      brids::lockstep::NodeArgv("brids_simulator", kConfig,
                                {"runtime.domain_id=183", "runtime.network.shared_memory=true"}),
      dir / "simulator.log", dir);
  const auto status = node.Wait(dds::In(30s));
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_TRUE(status.has_value()) << "still running after 30 s: " << node.Log();
  EXPECT_EQ(ExitCode(status), 1) << node.Log();
  EXPECT_LT(took, 10s) << node.Log();
  const std::string log = node.Log();
  EXPECT_NE(log.find("runtime.network.shared_memory is true but no iceoryx RouDi runs"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("RouDi not found - waiting"), std::string::npos) << log;  // iceoryx's own
}

// brids_launch on HelperConfig ("sleep 60"), started until its helper is: the launcher, and the
// RouDi it started.
class SharedMemoryLaunch : public ::testing::Test {
 protected:
  void Start(const std::string& name) {
    dir_ = TestDir(name);
    launch_.emplace(LaunchArgv(dir_, "sleep", "60"), dir_ / "launch.log", dir_);
    roudi_ = RouDiOnceHelperStarted(*launch_);
  }
  fs::path dir_;
  std::optional<Process> launch_;
  pid_t roudi_ = 0;
};

// RouDi is started before the nodes, and on SIGINT stopped after them: no daemon left.
TEST_F(SharedMemoryLaunch, LauncherStartsRouDiAndStopsItLastOnSigint) {
  SKIP_IF_ROUDI_RUNS();
  Start("shm_launch_sigint");
  Process& launch = *launch_;
  const pid_t roudi = roudi_;
  ASSERT_GT(roudi, 0) << launch.Log();
  EXPECT_TRUE(Alive(roudi));
  EXPECT_TRUE(dds::RouDiRunning());
  // Ready before the first node: its line comes first.
  EXPECT_LT(launch.Log().find("RouDi ready"), launch.Log().find("helper: started"));
  std::smatch config_m;
  const std::string started = launch.Log();
  ASSERT_TRUE(std::regex_search(started, config_m,
                                std::regex(R"(RouDi ready \(pid \d+, config ([^)]+)\))")));
  const fs::path roudi_config = config_m[1].str();
  EXPECT_TRUE(fs::is_regular_file(roudi_config)) << roudi_config;
  EXPECT_NE(brids::lockstep::ReadFile(roudi_config).find("size = 512"), std::string::npos);

  ASSERT_EQ(kill(launch.pid(), SIGINT), 0);
  const auto status = launch.Wait(dds::In(30s));
  ASSERT_TRUE(status.has_value()) << launch.Log();
  EXPECT_EQ(ExitCode(status), 130) << launch.Log();
  const std::string log = launch.Log();
  EXPECT_LT(log.find("helper: killed by signal"), log.find("RouDi (pid " + std::to_string(roudi)));
  EXPECT_NE(log.find("iceoryx RouDi (pid " + std::to_string(roudi) + ") stopped"),
            std::string::npos)
      << log;
  EXPECT_FALSE(Alive(roudi)) << "RouDi pid " << roudi << " outlived the launcher";
  EXPECT_FALSE(dds::RouDiRunning());
  EXPECT_FALSE(fs::exists(roudi_config.parent_path())) << roudi_config.parent_path();
}

// RouDi dying mid-run takes the nodes' shared memory: the run stops (exit 1) naming it.
TEST_F(SharedMemoryLaunch, RouDiGoneMidRunStopsTheRun) {
  SKIP_IF_ROUDI_RUNS();
  Start("shm_roudi_killed");
  Process& launch = *launch_;
  const pid_t roudi = roudi_;
  ASSERT_GT(roudi, 0) << launch.Log();
  ASSERT_EQ(kill(roudi, SIGKILL), 0);
  const auto status = launch.Wait(dds::In(30s));
  ASSERT_TRUE(status.has_value()) << launch.Log();
  EXPECT_EQ(ExitCode(status), 1) << launch.Log();
  EXPECT_NE(launch.Log().find("stopping: iceoryx RouDi (pid " + std::to_string(roudi) +
                              ") killed by signal"),
            std::string::npos)
      << launch.Log();
  EXPECT_FALSE(dds::RouDiRunning());
}

// A RouDi the launcher did not start is used, said so, and left running.
TEST(SharedMemory, ARunningRouDiIsUsedAndLeftRunning) {
  SKIP_IF_ROUDI_RUNS();
  const auto dir = TestDir("shm_roudi_reused");
  std::ofstream(dir / "roudi.toml") << dds::RouDiConfigToml();
  Process roudi({"iox-roudi", "-c", (dir / "roudi.toml").string(), "-l", "warning"},
                dir / "roudi.log", dir);
  ASSERT_TRUE(roudi.WaitForLog(std::string(dds::kRouDiReadyLine), dds::In(30s))) << roudi.Log();
  Process launch(LaunchArgv(dir, "true", ""), dir / "launch.log", dir);
  const auto status = launch.Wait(dds::In(30s));
  ASSERT_TRUE(status.has_value()) << launch.Log();
  EXPECT_EQ(ExitCode(status), 0) << launch.Log();
  EXPECT_NE(launch.Log().find("an iceoryx RouDi already runs on this machine"), std::string::npos)
      << launch.Log();
  EXPECT_EQ(RouDiPid(launch.Log()), 0) << launch.Log();
  EXPECT_TRUE(Alive(roudi.pid()));
  EXPECT_TRUE(dds::RouDiRunning());
  EXPECT_EQ(roudi.Stop(dds::In(20s)), 0) << roudi.Log();
}

// iceoryx carries same-machine samples outside DDS Security: the pair is refused at load with
// the place of the setting.
TEST(SharedMemory, SecurityWithSharedMemoryIsRefusedAtLoad) {
  const std::string text =
      "security { enabled: true dir: \"keys\" }\n"
      "runtime {\n  network {\n    shared_memory: true\n  }\n}\n";
  try {
    (void)brids::config::ParseConfig(text, "secure_shm.pbtxt");
    FAIL() << "accepted";
  } catch (const brids::config::ConfigError& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("secure_shm.pbtxt:4:5: runtime.network.shared_memory: ", 0), 0u)
        << e.what();
  }
  // Either alone loads.
  EXPECT_NO_THROW((void)brids::config::ParseConfig("runtime { network { shared_memory: true } }",
                                                   "shm_only.pbtxt"));
  EXPECT_NO_THROW((void)brids::config::ParseConfig("security { enabled: true dir: \"keys\" }",
                                                   "secure_only.pbtxt"));
  // An override counts too.
  EXPECT_THROW(
      (void)brids::config::ParseConfig("security { enabled: true dir: \"keys\" }",
                                       "secure_only.pbtxt", {"runtime.network.shared_memory=true"}),
      brids::config::ConfigError);
}

// Shared memory's queues hold a burst of at most 12 learners' samples (kShmLatchedDepth 16):
// 13 learners on one machine are refused at the field, 12 load.
TEST(SharedMemory, MoreThanTwelveLearnersOnOneMachineAreRefusedAtLoad) {
  const std::string text = "episode { agents: 13 }\nruntime { network { shared_memory: true } }\n";
  try {
    (void)brids::config::ParseConfig(text, "shm13.pbtxt");
    FAIL() << "accepted";
  } catch (const brids::config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("shm13.pbtxt:2:21: runtime.network.shared_memory: true with 13 learners", 0),
              0u)
        << what;
  }
  EXPECT_NO_THROW((void)brids::config::ParseConfig(
      "episode { agents: 12 } runtime { network { shared_memory: true } }", "shm12.pbtxt"));
  EXPECT_NO_THROW((void)brids::config::ParseConfig("episode { agents: 13 }", "udp13.pbtxt"));
}

// A lockstep run with shared memory (3 learners in one process, LISTENER) gets exactly the
// in-process numbers. Before the node runtime deepened its readers (ShmReaderDepth) it stalled
// at frame 0 or 1: iceoryx dropped all but the newest of a burst of samples. The observer stays
// on UDP (it joins after the launcher's RouDi is up; the records and merged tables are latched).
TEST(SharedMemoryLockstep, ThreeLearnersInOneProcessEqualTheInProcessRun) {
  SKIP_IF_ROUDI_RUNS();
  const auto dir = TestDir("shm_lockstep_equal");
  const std::vector<std::string> overrides{
      "runtime.domain_id=183",
      "runtime.network.shared_memory=true",
      "runtime.delivery=LISTENER",
      "episode.agents=3",
      "episode.episodes=2",
      "episode.iterations=100",
      "runtime.launch.node={kind: \"simulator\" essential: true},{kind: \"agent\" agent_ids: "
      "\"1-3\"},{kind: \"coordinator\" essential: true exit_ends_run: true}",
      "run.out_dir=\"" + (dir / "out").string() + "\""};
  Process launch(brids::lockstep::NodeArgv("brids_launch", kConfig, overrides), dir / "launch.log",
                 dir);
  ASSERT_TRUE(launch.WaitForLog("iceoryx RouDi ready", dds::In(30s))) << launch.Log();
  auto loaded = brids::config::LoadConfig(kConfig, overrides);
  loaded.config.mutable_runtime()->mutable_network()->set_shared_memory(false);
  dds::Domain domain(183, dds::CycloneXml(loaded.config.runtime().network()));
  dds::Participant participant(domain, "shm-test");
  brids::lockstep::Collector collector(participant);
  ASSERT_TRUE(collector.WaitComplete(2, 3, dds::In(120s))) << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();
  EXPECT_EQ(brids::lockstep::CompareWithInProcess(collector.collected(), kConfig, overrides), "");
}

}  // namespace
