// CoordinatorPhaseMachine: every row of its table (coordinator_phase.hpp), and the sentence
// each transition reports.
#include "coordinator/coordinator_phase.hpp"

#include <gtest/gtest.h>

namespace brids::coordinator {
namespace {

using P = CoordinatorPhase;
using C = EpisodeCollection::Phase;
using On = CoordinatorPhaseMachine::OnCollection;

TEST(CoordinatorPhase, ARunGoesThroughItsEpisodesAndEnds) {
  std::vector<std::string> said;
  CoordinatorPhaseMachine m(2, [&](const std::string& s) { said.push_back(s); });
  EXPECT_EQ(m.phase(), P::kDeploying);
  EXPECT_EQ(m.exit_code(), -1);
  m.Started();  // not before the deployment: ignored
  EXPECT_EQ(m.phase(), P::kDeploying);
  m.DeploymentUp(1);
  EXPECT_EQ(m.phase(), P::kStarting);
  EXPECT_EQ(m.episode(), 1u);
  m.Started();
  EXPECT_EQ(m.phase(), P::kRunning);
  EXPECT_EQ(m.Collection(C::kRunning, true), On::kWait);
  EXPECT_EQ(m.Collection(C::kCollecting, true), On::kWait);
  EXPECT_EQ(m.phase(), P::kCollecting);
  EXPECT_EQ(m.Collection(C::kComplete, true), On::kRecord);
  m.Recorded();
  EXPECT_EQ(m.phase(), P::kStarting);
  EXPECT_EQ(m.episode(), 2u);
  m.Started();
  EXPECT_EQ(m.Collection(C::kTimedOut, true), On::kRecord);  // straight from kRunning
  m.Recorded();
  EXPECT_EQ(m.phase(), P::kEnded);
  EXPECT_EQ(m.exit_code(), 0);
  m.Stop();  // after the end: stays ended
  EXPECT_EQ(m.phase(), P::kEnded);
  ASSERT_GE(said.size(), 2u);
  EXPECT_EQ(said[0], "Coordinator episode 1: deploying -> starting (the deployment is up).");
  EXPECT_EQ(said.back(),
            "Coordinator episode 2: collecting -> ended (recorded, the last episode).");
}

TEST(CoordinatorPhase, AResumedRunStartsAfterItsCheckpointAndAMissingDeploymentFails) {
  CoordinatorPhaseMachine resumed(5);
  resumed.DeploymentUp(4);
  EXPECT_EQ(resumed.episode(), 4u);
  EXPECT_EQ(resumed.first(), 4u);
  CoordinatorPhaseMachine missing(5);
  missing.DeploymentMissing();
  EXPECT_EQ(missing.phase(), P::kFailed);
  EXPECT_EQ(missing.exit_code(), 1);
  CoordinatorPhaseMachine stopped(5);
  stopped.Stop();
  EXPECT_EQ(stopped.phase(), P::kStopped);
  EXPECT_EQ(stopped.exit_code(), 0);
}

TEST(CoordinatorPhase, ALostSimulatorRunsTheEpisodeAgainOrFailsTheRun) {
  CoordinatorPhaseMachine m(3);
  m.DeploymentUp(1);
  m.Started();
  m.SimulatorLost();
  EXPECT_EQ(m.phase(), P::kInterrupted);
  EXPECT_EQ(m.interrupted(), 1u);
  m.SimulatorBack();
  EXPECT_EQ(m.phase(), P::kStarting);
  EXPECT_EQ(m.episode(), 1u);  // the same episode again
  m.Started();
  m.Collection(C::kCollecting, true);
  m.SimulatorLost();  // after the final frame: not an interruption
  EXPECT_EQ(m.phase(), P::kCollecting);
  EXPECT_EQ(m.interrupted(), 1u);  // for episode 1's record
  m.Collection(C::kComplete, true);
  m.Recorded();
  EXPECT_EQ(m.interrupted(), 0u);
  m.Started();
  m.SimulatorLost();
  m.SimulatorMissing();
  EXPECT_EQ(m.phase(), P::kFailed);
  EXPECT_EQ(m.exit_code(), 1);
}

TEST(CoordinatorPhase, AnOperatorAbortRunsTheEpisodeAgainWithoutRecordingIt) {
  CoordinatorPhaseMachine m(2);
  m.DeploymentUp(1);
  m.Started();
  m.OperatorAbort();
  EXPECT_EQ(m.phase(), P::kStarting);
  EXPECT_EQ(m.episode(), 1u);
  EXPECT_EQ(m.aborted_attempts(), 1u);
  m.OperatorAbort();  // nothing running: ignored
  EXPECT_EQ(m.aborted_attempts(), 1u);
}

TEST(CoordinatorPhase, AStallIsRecordedButASecondBeforeAnyFrameFailsTheRun) {
  CoordinatorPhaseMachine m(5);
  m.DeploymentUp(1);
  m.Started();
  EXPECT_EQ(m.Collection(C::kStalled, false), On::kRecord);  // the first stall: recorded
  EXPECT_TRUE(m.stalled());
  m.Recorded();
  m.Started();
  EXPECT_FALSE(m.stalled());
  EXPECT_EQ(m.Collection(C::kStalled, true), On::kRecord);  // it had frames: recorded
  m.Recorded();
  m.Started();
  EXPECT_EQ(m.Collection(C::kStalled, false), On::kFramesGone);
  EXPECT_EQ(m.phase(), P::kFailed);
  EXPECT_EQ(m.episode(), 3u);

  CoordinatorPhaseMachine ok(5);  // a good episode between two stalls: recorded
  ok.DeploymentUp(1);
  ok.Started();
  ok.Collection(C::kStalled, true);
  ok.Recorded();
  ok.Started();
  ok.Collection(C::kComplete, true);
  ok.Recorded();
  ok.Started();
  EXPECT_EQ(ok.Collection(C::kStalled, false), On::kRecord);
}

}  // namespace
}  // namespace brids::coordinator
