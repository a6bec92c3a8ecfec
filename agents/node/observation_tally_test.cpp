// ObservationTally: the unobserved frames of an episode and the remark the statistics carry.
#include "agents/node/observation_tally.hpp"

#include <gtest/gtest.h>

namespace brids::agents {
namespace {

TEST(ObservationTally, EveryFrameObservedIsNoRemark) {
  ObservationTally t;
  t.Begin(1);
  for (std::uint32_t f = 0; f < 5; ++f) t.Frame(f, "");
  EXPECT_EQ(t.frames(), 5u);
  EXPECT_EQ(t.unobserved(), 0u);
  EXPECT_EQ(t.Remark(), "");
}

TEST(ObservationTally, CountsEachUnobservedFrameOnceAndSaysFromWhen) {
  ObservationTally t;
  t.Begin(2);
  for (std::uint32_t f = 0; f < 12; ++f) t.Frame(f, "");
  for (std::uint32_t f = 12; f < 50; ++f) t.Frame(f, "robot 3");
  t.Frame(49, "robot 3");  // written again: the same frame
  t.Frame(30, "");         // an old one out of order: not counted
  EXPECT_EQ(t.frames(), 50u);
  EXPECT_EQ(t.unobserved(), 38u);
  EXPECT_EQ(t.Remark(),
            "no fresh pose of robot 3 on 38 of 50 frames of episode 2 (the first at "
            "frame 12)");
}

TEST(ObservationTally, NamesEverythingThatWasMissingAndBeginStartsOver) {
  ObservationTally t;
  t.Begin(3);
  t.Frame(4, "the insect");
  t.Frame(5, "");
  t.Frame(6, "robot 1");
  t.Frame(7, "robot 1 and the insect");
  EXPECT_EQ(t.Remark(),
            "no fresh pose of the insect, robot 1 or robot 1 and the insect on 3 of "
            "4 frames of episode 3 (the first at frame 4)");
  t.Begin(4);
  EXPECT_EQ(t.frames(), 0u);
  EXPECT_EQ(t.unobserved(), 0u);
  t.Frame(0, "robot 1");  // frame numbers start again
  EXPECT_EQ(t.unobserved(), 1u);
  EXPECT_EQ(t.Remark(),
            "no fresh pose of robot 1 on 1 of 1 frames of episode 4 (the first at "
            "frame 0)");
}

}  // namespace
}  // namespace brids::agents
