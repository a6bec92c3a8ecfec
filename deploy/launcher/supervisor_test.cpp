// Process supervision with real child processes (sh): restart, give-up, run end, stop.
#include "deploy/launcher/supervisor.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <thread>

namespace brids::launcher {
namespace {

using namespace std::chrono_literals;

ChildSpec Sh(const std::string& label, const std::string& script) {
  ChildSpec c;
  c.label = label;
  c.argv = {"sh", "-c", script};
  return c;
}

// 'c' restarted on failure up to 'restarts' times, 10 ms apart.
ChildSpec OnFailure(ChildSpec c, std::uint32_t restarts) {
  c.restart.set_mode(config::RestartPolicy::ON_FAILURE);
  c.restart.set_max_restarts(restarts);
  c.restart.set_backoff_s(0.01);
  return c;
}

struct Captured {
  std::mutex mutex;
  std::vector<std::string> out, err;
  SupervisorOptions Options(std::chrono::milliseconds grace = 2000ms) {
    SupervisorOptions o;
    o.grace = grace;
    o.sink = [this](std::string_view line, bool is_stderr) {
      std::lock_guard lock(mutex);
      (is_stderr ? err : out).emplace_back(line);
    };
    return o;
  }
  long Count(const std::vector<std::string>& lines, const std::string& line) {
    return std::count(lines.begin(), lines.end(), line);
  }
};

TEST(Supervisor, ForwardsLinesWithPrefixesPerStream) {
  Captured cap;
  Supervisor s({Sh("agent:2", "echo hello; echo oops >&2; printf 'no newline'")}, cap.Options());
  EXPECT_EQ(s.Run(), kExitOk);
  EXPECT_EQ(cap.Count(cap.out, "[agent:2] hello"), 1);
  EXPECT_EQ(cap.Count(cap.out, "[agent:2] no newline"), 1);
  EXPECT_EQ(cap.Count(cap.err, "[agent:2] oops"), 1);
}

TEST(Supervisor, RestartsOnFailureThenGivesUp) {
  Captured cap;
  const auto child = OnFailure(Sh("agent:1", "echo run; exit 3"), 2);
  Supervisor s({child}, cap.Options());
  EXPECT_EQ(s.Run(), kExitNodeGaveUp);
  EXPECT_EQ(cap.Count(cap.out, "[agent:1] run"), 3) << "first run + 2 restarts";
  EXPECT_EQ(cap.Count(cap.err, "[launch] agent:1: given up after 2 restarts"), 1);
}

TEST(Supervisor, EssentialNodeFailingForGoodStopsTheRun) {
  Captured cap;
  auto sim = Sh("simulator", "exit 1");
  sim.essential = true;
  const auto start = std::chrono::steady_clock::now();
  Supervisor s({sim, Sh("agent:1", "exec sleep 30")}, cap.Options());
  EXPECT_EQ(s.Run(), kExitEssentialFailed);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s) << "the sleeper was stopped";
}

// A node that exits 2 (bad config or input) would fail the same way again: it is given up at
// once, whatever its restart policy; an essential one ends the run naming its last error.
TEST(Supervisor, ExitStatusTwoIsNotRestarted) {
  Captured cap;
  const auto agent =
      OnFailure(Sh("agent:1",
                   "echo run; echo '12:00:00.000 error [agent-1] r.fis: no such file' >&2; "
                   "echo 'bye' >&2; exit 2"),
                3);
  Supervisor s({agent}, cap.Options());
  EXPECT_EQ(s.Run(), kExitNodeGaveUp);
  EXPECT_EQ(cap.Count(cap.out, "[agent:1] run"), 1) << "not restarted";
  EXPECT_EQ(cap.Count(cap.err,
                      "[launch] agent:1: not restarted: exit status 2 is a bad config "
                      "or input, it would fail the same way again"),
            1);

  Captured cap2;
  auto coordinator = OnFailure(Sh("coordinator", "echo 'error: x.fis:3: bad' >&2; exit 2"), 3);
  coordinator.essential = true;
  const auto start = std::chrono::steady_clock::now();
  Supervisor s2({coordinator, Sh("simulator", "exec sleep 30")}, cap2.Options());
  EXPECT_EQ(s2.Run(), kExitEssentialFailed);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
  EXPECT_EQ(cap2.Count(cap2.err,
                       "[launch] stopping: essential node coordinator given up (exited "
                       "with status 2); its last error: error: x.fis:3: bad"),
            1);
}

// The run needs at least one agent: when the last agent still up is given up, the run ends
// (exit 1) with one line naming it and its last error; one agent given up of two does not.
TEST(Supervisor, LastAgentGivenUpEndsTheRun) {
  Captured cap;
  auto agent = [](const std::string& label, const std::string& script) {
    auto c = OnFailure(Sh(label, script), 2);
    c.needed_group = "agent";
    return c;
  };
  auto coordinator = Sh("coordinator", "exec sleep 30");  // waits for agents, never ends
  coordinator.essential = true;
  coordinator.exit_ends_run = true;
  const auto start = std::chrono::steady_clock::now();
  Supervisor s({agent("agent:1", "echo 'fatal: one' >&2; exit 1"),
                agent("agent:2",
                      "sleep 0.5; echo 'error [agent-2] reward.fis: no such file' >&2; "
                      "echo 'shutting down' >&2; exit 1"),
                coordinator},
               cap.Options(500ms));
  EXPECT_EQ(s.Run(), kExitEssentialFailed);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s) << "the coordinator was stopped";
  EXPECT_EQ(cap.Count(cap.err, "[launch] agent:1: given up after 2 restarts"), 1);
  EXPECT_EQ(cap.Count(cap.err,
                      "[launch] stopping: agent:2 given up (exited with status 1) and no agent is "
                      "left (the run needs at least one); its last error: error [agent-2] "
                      "reward.fis: no such file"),
            1);
  long stopping = 0;
  for (const auto& line : cap.err) stopping += line.rfind("[launch] stopping:", 0) == 0;
  EXPECT_EQ(stopping, 1);
}

TEST(Supervisor, ExitEndsRunNodeFinishingStopsEveryoneWithZero) {
  Captured cap;
  auto coordinator = Sh("coordinator", "sleep 0.2; exit 0");
  coordinator.exit_ends_run = true;
  const auto start = std::chrono::steady_clock::now();
  Supervisor s({coordinator, Sh("agent:1", "exec sleep 30"), Sh("agent:2", "exec sleep 30")},
               cap.Options());
  EXPECT_EQ(s.Run(), kExitOk);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
}

// A child that reports the Cyclone handshake race while joining is started again at once
// (its restart policy is NEVER) and goes on; the other children are left alone.
TEST(Supervisor, ChildReportingTheHandshakeRaceWhileJoiningIsStartedAgain) {
  Captured cap;
  const std::string flag = testing::TempDir() + "/brids_race_" + std::to_string(getpid());
  std::remove(flag.c_str());
  std::remove((flag + ".joined").c_str());
  auto agent =
      Sh("agent:1", "if [ ! -e " + flag + " ]; then touch " + flag +
                        "; echo 'fsm: Begin handshake reply failed: begin_handshake_reply: "
                        "HandshakeMessageToken property challenge1 does not match "
                        "future_challenge(code: 200)' >&2; exec sleep 30; fi; echo joined; touch " +
                        flag + ".joined");
  // Ends the run once the second agent:1 has joined (polled for at most 10 s).
  auto coordinator = Sh("coordinator", "echo waiting; i=0; while [ ! -e " + flag +
                                           ".joined ] && [ $i -lt 200 ]; do sleep 0.05; "
                                           "i=$((i+1)); done; exit 0");
  coordinator.exit_ends_run = true;
  const auto start = std::chrono::steady_clock::now();
  Supervisor s({agent, coordinator}, cap.Options());
  EXPECT_EQ(s.Run(), kExitOk);
  std::remove(flag.c_str());
  std::remove((flag + ".joined").c_str());
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s) << "the first agent:1 was stopped";
  EXPECT_EQ(cap.Count(cap.out, "[agent:1] joined"), 1);
  EXPECT_EQ(cap.Count(cap.out, "[coordinator] waiting"), 1) << "the coordinator kept running";
  EXPECT_EQ(cap.Count(cap.err,
                      "[launch] agent:1: DDS Security handshake with a peer rejected "
                      "(the Cyclone DDS 0.10 handshake race, eclipse-cyclonedds#1895): "
                      "starting it again with a new participant"),
            1);
}

TEST(Supervisor, StopRequestTerminatesChildrenAndKillsStragglersAfterGrace) {
  Captured cap;
  Supervisor s({Sh("agent:1", "echo $$; exec sleep 30"),
                Sh("stubborn", "trap '' TERM; echo $$; while :; do sleep 0.05; done")},
               cap.Options(300ms));
  std::thread stopper([&] {
    // Wait (with a deadline) until both children printed their pid.
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard lock(cap.mutex);
        if (cap.out.size() >= 2) break;
      }
      std::this_thread::sleep_for(10ms);
    }
    s.RequestStop(SIGTERM);
  });
  EXPECT_EQ(s.Run(), 128 + SIGTERM);
  stopper.join();
  ASSERT_EQ(cap.out.size(), 2u);
  for (const auto& line : cap.out) {
    const pid_t pid = std::stoi(line.substr(line.find("] ") + 2));
    EXPECT_NE(kill(pid, 0), 0) << line << " still running";
  }
  EXPECT_EQ(cap.Count(cap.err, "[launch] stubborn: still running after the grace period, SIGKILL"),
            1);
}

// Start order (supervisor.hpp): a child after_frame_path starts once every child with an
// up_line has written it on stderr; the up_line child says so only after 300 ms, so a
// coordinator started at once would say "started" before it.
TEST(Supervisor, NodesOffTheFramePathStartOnceTheNodesOnItAreUp) {
  Captured cap;
  auto sim = Sh("simulator", "sleep 0.3; echo 'info [simulator] up: domain 7' >&2; exec sleep 30");
  sim.up_line = "up: domain";
  auto agent = Sh("agent:1", "echo 'info [agent-1] up: domain 7' >&2; exec sleep 30");
  agent.up_line = "up: domain";
  auto coordinator = Sh("coordinator", "echo 'coordinator ran'; exit 0");
  coordinator.after_frame_path = true;
  coordinator.exit_ends_run = true;
  Supervisor s({coordinator, sim, agent}, cap.Options());
  EXPECT_EQ(s.Run(), kExitOk);
  auto at = [&](const std::string& prefix) {
    return std::find_if(cap.err.begin(), cap.err.end(),
                        [&](const std::string& l) { return l.rfind(prefix, 0) == 0; }) -
           cap.err.begin();
  };
  const auto started = at("[launch] coordinator: started (pid");
  ASSERT_LT(started, static_cast<long>(cap.err.size())) << "the coordinator was started";
  EXPECT_GT(started, at("[simulator] info [simulator] up: domain 7"));
  EXPECT_GT(started, at("[agent:1] info [agent-1] up: domain 7"));
  EXPECT_EQ(cap.Count(cap.out, "[coordinator] coordinator ran"), 1);
}

// Never a hang: a node that exits without saying it is up releases the others, and one that
// never says it holds them only until frame_path_startup, then they start with a line naming it.
TEST(Supervisor, ANodeThatNeverSaysItIsUpHoldsTheOthersOnlyUntilTheDeadline) {
  Captured cap;
  auto options = cap.Options();
  options.frame_path_startup = 300ms;
  auto quiet = Sh("simulator", "exec sleep 30");
  quiet.up_line = "up: domain";
  auto gone = Sh("agent:1", "exit 0");
  gone.up_line = "up: domain";
  auto coordinator = Sh("coordinator", "exit 0");
  coordinator.after_frame_path = true;
  coordinator.exit_ends_run = true;
  const auto start = std::chrono::steady_clock::now();
  Supervisor s({quiet, gone, coordinator}, options);
  EXPECT_EQ(s.Run(), kExitOk);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
  EXPECT_EQ(cap.Count(cap.err,
                      "[launch] coordinator: starting it although simulator did not say it is "
                      "up within 300 ms"),
            1);
}

// A run that ends before the frame's path is up never starts the children held back.
TEST(Supervisor, AHeldNodeIsNeverStartedWhenTheRunEndsFirst) {
  Captured cap;
  auto sim = Sh("simulator", "echo 'bad config' >&2; exit 1");
  sim.up_line = "up: domain";
  sim.essential = true;
  auto coordinator = Sh("coordinator", "echo 'coordinator ran'; exit 0");
  coordinator.after_frame_path = true;
  Supervisor s({sim, coordinator}, cap.Options());
  EXPECT_EQ(s.Run(), kExitEssentialFailed);
  EXPECT_EQ(cap.Count(cap.out, "[coordinator] coordinator ran"), 0);
  EXPECT_TRUE(std::none_of(cap.err.begin(), cap.err.end(), [](const std::string& l) {
    return l.rfind("[launch] coordinator: started", 0) == 0;
  }));
}

}  // namespace
}  // namespace brids::launcher
