// Multi-process DDS tests over loopback, one process per node: brids_dds_probe (a node on
// the BRIDS runtime) against the independent C reader and against readers in this process.
// Domain ids 190..199 are reserved for these tests.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"

extern char** environ;

namespace brids::dds {
namespace {

using namespace std::chrono_literals;

const std::string kBin = std::string(BRIDS_BINARY_DIR) + "/bin/";

// A child process, killed with SIGKILL if still running when destroyed.
class Child {
 public:
  explicit Child(std::vector<std::string> argv, std::vector<std::string> extra_env = {}) {
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    std::vector<std::string> env_strings = std::move(extra_env);
    for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
    std::vector<char*> env;
    for (auto& e : env_strings) env.push_back(e.data());
    env.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], nullptr, nullptr, args.data(), env.data()) != 0) pid_ = -1;
  }
  ~Child() {
    if (pid_ > 0 && !status_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  [[nodiscard]] pid_t pid() const { return pid_; }
  // The wait status once the child exited; nullopt at 'deadline'.
  std::optional<int> Wait(Deadline deadline) {
    while (!status_) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        status_ = status;
        break;
      }
      if (Clock::now() >= deadline) break;
      std::this_thread::sleep_for(5ms);
    }
    return status_;
  }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

int ExitCode(const std::optional<int>& status) {
  return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

// A probe re-publishing every topic with pattern 'k' every 50 ms.
Child Probe(int domain, int k) {
  std::vector<std::string> argv{kBin + "brids_dds_probe",
                                "--domain",
                                std::to_string(domain),
                                "--publish-all",
                                std::to_string(k),
                                "--log-level",
                                "warn",
                                "--repeat-ms",
                                "50"};
  // A hostile CYCLONEDDS_URI: the runtime's generated XML must win.
  return Child(argv, {"CYCLONEDDS_URI=<CycloneDDS><Domain><General><Interfaces><Bogus/>"});
}

TEST(IndependentReader, DecodesEveryTopicWrittenThroughBridsDds) {
  Child reader({kBin + "brids_independent_reader", "190", "5", "20"});
  ASSERT_GT(reader.pid(), 0);
  Child probe = Probe(190, 5);
  ASSERT_GT(probe.pid(), 0);
  EXPECT_EQ(ExitCode(reader.Wait(In(30s))), 0) << "see the reader's OK/MISSING lines above";
}

TEST(Liveliness, KillMinusNineOfAWriterIsNoticedWithinTwoSeconds) {
  Domain domain(191, CycloneXml(config::Network()));
  Participant participant(domain, "liveliness-test");
  Reader<wire::Action> actions(participant, kActionTopic);
  Child probe = Probe(191, 3);
  const auto got = actions.WaitFor([](const wire::Action& a) { return a.agent_id == 3; }, In(20s));
  ASSERT_TRUE(got.has_value());
  ASSERT_TRUE(internal::PollUntil([&] { return actions.Liveliness().alive == 1; }, In(5s), 5ms));

  ASSERT_EQ(kill(probe.pid(), SIGKILL), 0);
  const auto killed = Clock::now();
  ASSERT_TRUE(probe.Wait(In(5s)).has_value());
  bool noticed = false;
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        const auto status = actions.Liveliness();
        for (const auto& s : actions.Take()) {
          noticed |= s.info.instance_state != InstanceState::kAlive && s.data.agent_id == 3;
        }
        return status.alive == 0 && noticed;
      },
      In(5s), 5ms));
  const auto took = Clock::now() - killed;
  std::printf(
      "kill -9 noticed after %lld ms\n",
      static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(took).count()));
  EXPECT_LT(took, 2s) << std::chrono::duration_cast<std::chrono::milliseconds>(took).count()
                      << " ms";
}

// Three writers killed together (a host of three learners): each is noticed not alive, though
// the reader's liveliness-changed status names only the last that changed. The probes' leases
// are 1 s for liveliness and 30 s for their participants, so all three are still matched when
// the status counts them not alive; LiveWriters is updated once then. Before its listener it
// took one of them and kept the other two "alive" until their participants' leases ran out.
// Domain 194.
TEST(Liveliness, WritersKilledTogetherAreEachNoticedNotAlive) {
  Domain domain(194, CycloneXml(config::Network()));
  Participant participant(domain, "liveliness-together-test");
  Reader<wire::Frame> frames(participant, kFrameTopic);
  Reader<wire::Frame> watch(participant, kFrameTopic);  // its status only, never Update'd
  LiveWriters live;
  std::vector<std::unique_ptr<Child>> probes;
  for (int k = 6; k <= 8; ++k) {
    probes.push_back(std::make_unique<Child>(std::vector<std::string>{
        kBin + "brids_dds_probe", "--domain", "194", "--publish-all", std::to_string(k),
        "--log-level", "warn", "--repeat-ms", "50", "--linger", "60", "--set",
        "runtime.network.lease_duration_s=30", "--set", "runtime.liveliness_lease_s=1"}));
    ASSERT_GT(probes.back()->pid(), 0);
  }
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        live.Update(frames);
        return live.alive_count() == 3;
      },
      In(20s), 5ms));
  const std::set<dds_instance_handle_t> writers = live.alive();
  for (const auto& p : probes) ASSERT_EQ(kill(p->pid(), SIGKILL), 0);
  for (const auto& p : probes) ASSERT_TRUE(p->Wait(In(5s)).has_value());
  ASSERT_TRUE(
      internal::PollUntil([&] { return watch.Liveliness().not_alive == 3; }, In(10s), 5ms));
  ASSERT_EQ(frames.Matched().current, 3u) << "unmatched already: the test shows nothing";
  live.Update(frames);
  for (const dds_instance_handle_t h : writers) EXPECT_FALSE(live.Alive(h)) << std::hex << h;
  EXPECT_EQ(live.alive_count(), 0u);
}

TEST(Shutdown, SigtermExitsZeroAndDisposesInstances) {
  Domain domain(192, CycloneXml(config::Network()));
  Participant participant(domain, "shutdown-test");
  Reader<wire::Pose> poses(participant, kPoseTopic);
  Child probe = Probe(192, 4);
  ASSERT_TRUE(poses.WaitFor([](const wire::Pose& p) { return p.entity_id == 4; }, In(20s)));
  ASSERT_EQ(kill(probe.pid(), SIGTERM), 0);
  EXPECT_EQ(ExitCode(probe.Wait(In(10s))), 0);
  bool disposed = false;
  EXPECT_TRUE(internal::PollUntil(
      [&] {
        for (const auto& s : poses.Take()) {
          disposed |= s.info.instance_state == InstanceState::kDisposed && s.data.entity_id == 4;
        }
        return disposed;
      },
      In(5s), 5ms));
}

// Unicast discovery with the default index range fits only 10 participants; the generated
// XML raises it. 12 processes + this one must all be discovered.
TEST(Discovery, MoreThanTenParticipantsFitOneDomain) {
  constexpr int kProbes = 12;
  Domain domain(193, CycloneXml(config::Network()));
  Participant participant(domain, "discovery-test");
  Reader<wire::EpisodeStats> stats(participant, kEpisodeStatsTopic);  // latched: no race
  std::vector<std::unique_ptr<Child>> probes;
  for (int k = 1; k <= kProbes; ++k) {
    probes.push_back(std::make_unique<Child>(
        std::vector<std::string>{kBin + "brids_dds_probe", "--domain", "193", "--publish-all",
                                 std::to_string(k), "--log-level", "warn"}));
  }
  std::vector<bool> seen(kProbes + 1, false);
  int count = 0;
  internal::PollUntil(
      [&] {
        for (const auto& s : stats.Take()) {
          const int id = s.data.agent_id;
          if (s.info.valid && id >= 1 && id <= kProbes && !seen[static_cast<std::size_t>(id)]) {
            seen[static_cast<std::size_t>(id)] = true;
            ++count;
          }
        }
        return count == kProbes;
      },
      In(60s), 10ms);
  EXPECT_EQ(count, kProbes);
}

}  // namespace
}  // namespace brids::dds
