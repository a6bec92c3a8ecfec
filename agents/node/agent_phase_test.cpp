// The agent's transition table (agent_phase.hpp), row by row: what the agent does when a
// START, an ABORT, a frame, its final frame or its merged table arrives in each phase.
#include "agents/node/agent_phase.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace brids::agents {
namespace {

using Phase = AgentPhase;
using M = AgentPhaseMachine;

struct Machine {
  explicit Machine(bool lockstep = true, bool evaluating = false, std::uint32_t period = 1)
      : m({.agent_id = 2, .lockstep = lockstep, .evaluating = evaluating, .share_period = period},
          [this](const std::string& s) { said.push_back(s); }) {}
  // Begins 'n' and acts on frames 0..last of it.
  void Run(std::uint32_t n, std::uint32_t last = 0) {
    ASSERT_EQ(m.Start(n), M::OnStart::kPend);
    ASSERT_TRUE(m.CanBegin(n));
    m.Begin(n);
    for (std::uint32_t f = 0; f <= last; ++f) m.Acted(f);
  }
  M m;
  std::vector<std::string> said;
};

TEST(AgentPhase, StartsArePendedOnlyForALaterEpisodeOrTheAbortedOneAgain) {
  Machine a;
  EXPECT_EQ(a.m.phase(), Phase::kIdle);
  EXPECT_EQ(a.m.Start(0), M::OnStart::kIgnore);
  a.Run(1, 3);
  EXPECT_EQ(a.m.Start(1), M::OnStart::kIgnore);  // its own START again, running
  a.m.Finished(4);
  EXPECT_EQ(a.m.Start(1), M::OnStart::kIgnore);  // finished
  a.m.Settled("merged");
  EXPECT_EQ(a.m.Start(1), M::OnStart::kIgnore);  // settled
  EXPECT_EQ(a.m.Start(2), M::OnStart::kPend);
  a.m.Begin(2);
  EXPECT_EQ(a.m.Abort(2, std::nullopt), M::OnAbort::kRollBack);
  EXPECT_EQ(a.m.Start(1), M::OnStart::kIgnore);
  EXPECT_EQ(a.m.Start(2), M::OnStart::kPend);  // the aborted episode again
}

TEST(AgentPhase, LockstepStartOfALaterEpisodeWhileRunningMeansItWentOnWithoutIt) {
  Machine lockstep;
  lockstep.Run(1, 10);
  EXPECT_EQ(lockstep.m.Start(2), M::OnStart::kPendGoneOn);
  EXPECT_EQ(lockstep.m.phase(), Phase::kSettled);  // no merged table comes for it
  EXPECT_TRUE(lockstep.m.CanBegin(2));
  EXPECT_EQ(lockstep.said.back(),
            "Agent 2 episode 1: running -> settled (START 2 came while it ran: the episode went "
            "on without it).");
  Machine real_time(false);
  real_time.Run(1, 10);
  EXPECT_EQ(real_time.m.Start(2), M::OnStart::kPend);  // waits for episode 1's final frame
  EXPECT_EQ(real_time.m.phase(), Phase::kRunning);
  EXPECT_FALSE(real_time.m.CanBegin(2));
}

TEST(AgentPhase, AbortForgetsThePendingStartFirstElseRollsBackTheCurrentEpisodeOnce) {
  Machine a;
  EXPECT_EQ(a.m.Abort(1, std::nullopt), M::OnAbort::kIgnore);  // idle: nothing begun
  EXPECT_EQ(a.m.Abort(1, 1u), M::OnAbort::kForgetStart);
  a.Run(1, 2);
  EXPECT_EQ(a.m.Abort(2, std::nullopt), M::OnAbort::kIgnore);  // not this episode
  EXPECT_EQ(a.m.Abort(2, 2u), M::OnAbort::kForgetStart);
  EXPECT_EQ(a.m.Abort(1, std::nullopt), M::OnAbort::kRollBack);
  EXPECT_EQ(a.m.phase(), Phase::kAborted);
  EXPECT_EQ(a.m.Abort(1, std::nullopt), M::OnAbort::kIgnore);  // once
  // Finished and settled episodes roll back too (the coordinator discards the attempt).
  for (bool settle : {false, true}) {
    Machine b;
    b.Run(1, 2);
    b.m.Finished(3);
    if (settle) b.m.Settled("merged");
    EXPECT_EQ(b.m.Abort(1, std::nullopt), M::OnAbort::kRollBack);
  }
}

TEST(AgentPhase, BeginWaitsForTheMergedTableOfTheEpisodeBeforeOnly) {
  Machine a(true, false, 2);  // episodes 2, 4, ... share
  a.Run(1, 5);
  a.m.Finished(6);
  EXPECT_EQ(a.m.phase(), Phase::kSettled);  // episode 1 does not share
  EXPECT_EQ(a.m.Start(2), M::OnStart::kPend);
  a.m.Begin(2);
  EXPECT_FALSE(a.m.CanBegin(3));  // running
  a.m.Finished(6);
  EXPECT_EQ(a.m.phase(), Phase::kFinished);
  EXPECT_FALSE(a.m.CanBegin(3));  // episode 2's merged table is due
  EXPECT_TRUE(a.m.CanBegin(4));   // a START past it does not wait
  a.m.Settled("its merged table adopted");
  EXPECT_EQ(a.m.phase(), Phase::kSettled);
  EXPECT_TRUE(a.m.CanBegin(3));
  EXPECT_EQ(a.said.back(), "Agent 2 episode 2: finished -> settled (its merged table adopted).");
  a.m.Settled("again");  // only from kFinished
  EXPECT_EQ(a.said.back(), "Agent 2 episode 2: finished -> settled (its merged table adopted).");
  // Evaluation mode: no merged table is ever due.
  Machine e(true, true, 1);
  e.Run(1, 1);
  e.m.Finished(2);
  EXPECT_EQ(e.m.phase(), Phase::kSettled);
  // An aborted episode begins again at once.
  Machine r;
  r.Run(1, 1);
  r.m.Finished(2);
  r.m.Abort(1, std::nullopt);
  EXPECT_TRUE(r.m.CanBegin(2));
  EXPECT_TRUE(r.m.CanBegin(1));
}

TEST(AgentPhase, BeginResumesAtTheFirstLockstepTrainingEpisodeAndDropsARealTimeRerunsAttempt) {
  Machine a;
  ASSERT_EQ(a.m.Start(3), M::OnStart::kPend);
  EXPECT_TRUE(a.m.Begin(3).resume);  // idle: this process's first episode
  EXPECT_EQ(a.said.back(), "Agent 2 episode 3: idle -> running (START 3).");
  a.m.Finished(1);
  EXPECT_FALSE(a.m.Begin(4).resume);
  EXPECT_FALSE(Machine(false).m.Begin(1).resume);       // real time: no resume
  EXPECT_FALSE(Machine(true, true).m.Begin(1).resume);  // evaluation: no resume
  Machine rt(false);
  rt.Run(1, 3);
  rt.m.Abort(1, std::nullopt);
  const auto rerun = rt.m.Begin(1);
  EXPECT_TRUE(rerun.drop_attempt);
  EXPECT_EQ(rt.said.back(), "Agent 2 episode 1: aborted -> running (its START again, a rerun).");
  EXPECT_EQ(rt.m.last_frame(), 0u);
  EXPECT_FALSE(rt.m.acted_in_episode());
  Machine ls;
  ls.Run(1, 3);
  ls.m.Abort(1, std::nullopt);
  EXPECT_FALSE(ls.m.Begin(1).drop_attempt);  // lockstep: nothing was written in between
}

TEST(AgentPhase, LockstepFramesActSitOutOrRepeatTheAction) {
  Machine a;
  EXPECT_EQ(a.m.Frame(1, 0), M::OnFrame::kIgnore);  // before its START: kept
  a.m.Start(1);
  a.m.Begin(1);
  EXPECT_EQ(a.m.Frame(2, 0), M::OnFrame::kIgnore);  // another episode
  EXPECT_EQ(a.m.Frame(1, 5), M::OnFrame::kSitOut);  // no action yet in the run: under way
  EXPECT_EQ(a.m.Frame(1, 0), M::OnFrame::kHandle);
  a.m.Acted(0);
  EXPECT_EQ(a.m.Frame(1, 0), M::OnFrame::kActionAgain);
  EXPECT_EQ(a.m.Frame(1, 1), M::OnFrame::kHandle);
  a.m.Acted(1);
  EXPECT_EQ(a.m.Frame(1, 0), M::OnFrame::kIgnore);  // older
  EXPECT_EQ(a.m.Frame(1, 1), M::OnFrame::kActionAgain);
  a.m.Finished(2);
  EXPECT_EQ(a.m.Frame(1, 2), M::OnFrame::kIgnore);  // finished
  // Having acted in an earlier episode, a later episode's frame 3 is acted on (not sat out).
  a.m.Settled("merged");
  a.m.Start(2);
  a.m.Begin(2);
  EXPECT_EQ(a.m.Frame(2, 3), M::OnFrame::kHandle);
  // Sitting out: settled, no merged table due.
  Machine late;
  late.m.Start(2);
  late.m.Begin(2);
  late.m.SatOut(50);
  EXPECT_EQ(late.m.phase(), Phase::kSettled);
  EXPECT_TRUE(late.m.CanBegin(3));
  EXPECT_EQ(late.said.back(),
            "Agent 2 episode 2: running -> settled (frame 50 came before this process acted: it "
            "sits the episode out).");
}

TEST(AgentPhase, RealTimeDecidesOncePerFrame) {
  Machine a(false);
  a.Run(1);
  EXPECT_FALSE(a.m.FreshFrame(0));
  EXPECT_TRUE(a.m.FreshFrame(1));
  a.m.Start(2);
  a.m.Finished(7);
  a.m.Begin(2);
  EXPECT_TRUE(a.m.FreshFrame(0));  // nothing acted on in episode 2 yet
}

}  // namespace
}  // namespace brids::agents
