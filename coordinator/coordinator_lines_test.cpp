// The coordinator's composite log lines: whole sentences, the facts where they belong.
#include "coordinator/coordinator_lines.hpp"

#include <gtest/gtest.h>

namespace brids::coordinator::lines {
namespace {

TEST(CoordinatorLines, MissingListJoinsAgentsAndNodes) {
  EXPECT_EQ(MissingList({2}, {}), "agent 2");
  EXPECT_EQ(MissingList({1, 3}, {}), "agents 1 and 3");
  EXPECT_EQ(MissingList({1, 2}, {"the simulator"}), "agents 1, 2 and the simulator");
  EXPECT_EQ(MissingList({}, {"the simulator"}), "the simulator");
}

TEST(CoordinatorLines, EachLineIsOneSentenceWithItsFacts) {
  EXPECT_EQ(DeploymentMissing(2.0, {3}, {"the simulator"}),
            "The deployment was not on the bus within runtime.start_timeout_s (2.0 s): agent 3 "
            "and the simulator are missing, so the coordinator exits.");
  EXPECT_EQ(DeploymentMissing(120.0, {3}, {}),
            "The deployment was not on the bus within runtime.start_timeout_s (120.0 s): agent 3 "
            "is missing, so the coordinator exits.");
  EXPECT_EQ(FrameSourceLost(2, "simulator", "frame", 50),
            "episode 2: the simulator is gone (its frame writer lost liveliness) after frame 50: "
            "the attempt is discarded (ABORT); the episode runs again from its start when a "
            "simulator is back");
  EXPECT_EQ(SimulatorNotBack(2, 120.0, "brids/frame"),
            "Episode 2: no simulator came back within runtime.start_timeout_s (120.0 s; no live "
            "writer of brids/frame), so the coordinator exits.");
  EXPECT_EQ(Stalled(1, "brids/frame", 30.0, 9, "writer (publication 0x1a)"),
            "Episode 1 stalled: no new frame on brids/frame for 30.0 s "
            "(runtime.frame_stall_timeout_s) after frame 9 while its writer (publication 0x1a) "
            "is alive and no e-stop is engaged, so the coordinator aborts it, records it with "
            "its agents absent and goes on.");
  EXPECT_NE(Stalled(1, "brids/frame", 30.0, std::nullopt, "w").find(" since its START while"),
            std::string::npos);
  EXPECT_EQ(FramesGone(3, "brids/frame", 30.0, "writer (publication 0x1a)"),
            "Episode 3 stalled before its first frame, right after episode 2 stalled: "
            "brids/frame's writer (publication 0x1a) is alive but published no frame for 30.0 s "
            "(runtime.frame_stall_timeout_s), so the frame source is gone for good and the "
            "coordinator exits.");
  EXPECT_EQ(CollectTimedOut(4, 3.0),
            "Episode 4 waited runtime.collect_timeout_s (3.0 s) after its final frame and goes "
            "on without what is still missing.");
  EXPECT_EQ(RecordedWithout(2, 3, "no observation: x"),
            "Episode 2 is recorded without agent 3: no observation: x.");
  EXPECT_EQ(ForeignWriter("statistics", 2, 0xabc, 1),
            "ignored statistics for agent 2 from a writer that is not agent 2's own (publication "
            "0xabc): only the agent's labelled writers count for it [1 such writers]");
}

}  // namespace
}  // namespace brids::coordinator::lines
