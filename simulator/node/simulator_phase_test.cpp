// The simulator's transition table (simulator_phase.hpp), row by row: what it does when a
// START, an ABORT, an operator command, the final frame or a fully acted frame arrives in each
// phase.
#include "simulator/node/simulator_phase.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace brids::sim {

namespace {

using Phase = SimulatorPhase;
using M = SimulatorPhaseMachine;

struct Machine {
  Machine() : m([this](const std::string& s) { said.push_back(s); }) {}
  M m;
  std::vector<std::string> said;
};

TEST(SimulatorPhase, CoordinatorStartsALaterEpisodeTheAbortedOneAgainOrOverItsOwn) {
  Machine a;
  EXPECT_EQ(a.m.phase(), Phase::kIdle);
  EXPECT_FALSE(a.m.running());
  EXPECT_FALSE(a.m.TakesStart(0));
  EXPECT_TRUE(a.m.TakesStart(1));
  a.m.Start(1, false, "brids/episode START");
  EXPECT_EQ(a.said.back(), "Simulator episode 1: idle -> running (brids/episode START).");
  EXPECT_TRUE(a.m.running());
  EXPECT_FALSE(a.m.TakesStart(1));  // its own START again (a late sample): not a restart
  EXPECT_TRUE(a.m.TakesStart(2));
  a.m.Ended(200);
  EXPECT_EQ(a.m.phase(), Phase::kEnded);
  EXPECT_FALSE(a.m.TakesStart(1));
  EXPECT_TRUE(a.m.TakesStart(2));
  a.m.Start(2, false, "brids/episode START");
  ASSERT_TRUE(a.m.Abort(2, "brids/episode ABORT"));
  EXPECT_EQ(a.m.phase(), Phase::kAborted);
  EXPECT_TRUE(a.m.TakesStart(2));  // the aborted episode run again
  EXPECT_FALSE(a.m.TakesStart(1));
  // An episode of its own (no coordinator) gives way to any coordinator START.
  Machine own;
  own.m.Start(5, true, "started by the simulator: no coordinator");
  EXPECT_TRUE(own.m.own());
  EXPECT_TRUE(own.m.TakesStart(1));
  own.m.Start(1, false, "brids/episode START");
  EXPECT_FALSE(own.m.own());
}

TEST(SimulatorPhase, AbortStopsOnlyTheRunningOrPausedEpisode) {
  Machine a;
  EXPECT_FALSE(a.m.Abort(0, "x"));  // idle
  a.m.Start(1, false, "s");
  EXPECT_FALSE(a.m.Abort(2, "x"));  // another episode
  EXPECT_TRUE(a.m.Abort(1, "operator ABORT_EPISODE"));
  EXPECT_EQ(a.said.back(), "Simulator episode 1: running -> aborted (operator ABORT_EPISODE).");
  EXPECT_FALSE(a.m.Abort(1, "x"));  // once
  a.m.Start(1, false, "s");
  a.m.Ended(10);
  EXPECT_FALSE(a.m.Abort(1, "x"));  // ended: nothing to stop
  Machine p;
  p.m.Start(1, false, "s");
  ASSERT_EQ(p.m.AllActed(true, 3), M::OnAllActed::kPause);
  EXPECT_TRUE(p.m.Abort(1, "x"));
  EXPECT_EQ(p.m.phase(), Phase::kAborted);
}

TEST(SimulatorPhase, TheEStopPausesTheLockstepOnceAndTheClearResumesIt) {
  Machine a;
  a.m.Start(1, false, "s");
  EXPECT_EQ(a.m.AllActed(false, 0), M::OnAllActed::kStep);
  EXPECT_EQ(a.m.AllActed(true, 7), M::OnAllActed::kPause);
  EXPECT_EQ(a.said.back(),
            "Simulator episode 1: running -> paused (frame 7: the e-stop is latched).");
  EXPECT_TRUE(a.m.running());  // actions still count while paused
  EXPECT_EQ(a.m.AllActed(true, 7), M::OnAllActed::kHold);
  EXPECT_EQ(a.m.AllActed(false, 7), M::OnAllActed::kResumeStep);
  EXPECT_EQ(a.m.phase(), Phase::kRunning);
  EXPECT_EQ(a.m.AllActed(false, 8), M::OnAllActed::kStep);
  // A new episode while paused runs (and pauses at its frame 0 again, said again).
  a.m.AllActed(true, 9);
  a.m.Start(2, false, "s");
  EXPECT_EQ(a.m.phase(), Phase::kRunning);
  EXPECT_EQ(a.m.AllActed(true, 0), M::OnAllActed::kPause);
  // Not running: nothing is stepped.
  Machine idle;
  EXPECT_EQ(idle.m.AllActed(false, 0), M::OnAllActed::kHold);
}

TEST(SimulatorPhase, TheFinalFrameEndsARunningOrPausedEpisodeOnly) {
  Machine a;
  a.m.Ended(3);
  EXPECT_EQ(a.m.phase(), Phase::kIdle);
  a.m.Start(1, false, "s");
  a.m.Ended(200);
  EXPECT_EQ(a.said.back(), "Simulator episode 1: running -> ended (its final frame 200).");
  a.m.Start(2, false, "s");
  a.m.Abort(2, "x");
  a.m.Ended(5);  // a late tracker frame of the aborted attempt
  EXPECT_EQ(a.m.phase(), Phase::kAborted);
}

}  // namespace
}  // namespace brids::sim
