// AgentWriters on hand-worked cases: who is up, whose writer is chosen at START, who is gone.
#include "coordinator/agent_writers.hpp"

#include <gtest/gtest.h>

namespace brids::coordinator {
namespace {

TEST(AgentWriters, AnAgentIsUpWhileAnAnnouncedWriterIsNotLost) {
  AgentWriters w(3);
  EXPECT_EQ(w.Down(), (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_FALSE(w.Announced(1, 0x10));
  EXPECT_FALSE(w.Announced(1, 0x10));  // the same writer again: nothing new
  EXPECT_FALSE(w.Announced(3, 0x30));
  EXPECT_TRUE(w.Up(1));
  EXPECT_EQ(w.Down(), std::vector<std::uint32_t>{2});
  EXPECT_TRUE(w.Lost({0x10}).empty());  // not taking part in an episode: only forgotten
  EXPECT_FALSE(w.Up(1));
  EXPECT_EQ(w.Down(), (std::vector<std::uint32_t>{1, 2}));
}

TEST(AgentWriters, TheOldestLiveWriterStandsForTheAgentAndItsLossMakesItGoneOnce) {
  AgentWriters w(2);
  w.Announced(1, 0x10);
  EXPECT_TRUE(w.Announced(1, 0x11));  // a second process with id 1
  w.Announced(2, 0x20);
  w.Begin({1, 2});
  EXPECT_TRUE(w.Lost({0x11}).empty());  // the later process left: agent 1 is still there
  EXPECT_FALSE(w.Gone(1));
  EXPECT_TRUE(w.Up(1));
  EXPECT_EQ(w.Lost({0x10, 0x20}), (std::vector<std::uint32_t>{1, 2}));
  EXPECT_TRUE(w.Gone(1));
  EXPECT_TRUE(w.Lost({0x10}).empty());  // said once
  // A restarted agent 1 announces itself: up again, and chosen at the next START.
  EXPECT_FALSE(w.Announced(1, 0x12));
  EXPECT_TRUE(w.Up(1));
  w.Begin({1});
  EXPECT_FALSE(w.Gone(1));
  EXPECT_FALSE(w.Gone(2));  // not taking part: never gone from it
  EXPECT_EQ(w.Lost({0x12}), std::vector<std::uint32_t>{1});
}

TEST(AgentWriters, ATakingPartAgentNotSeenAtStartGetsTheFirstWriterThatAnnouncesItself) {
  AgentWriters w(2);
  w.Begin({1, 2});
  w.Announced(2, 0x21);
  w.Announced(2, 0x22);
  EXPECT_TRUE(w.Lost({0x22}).empty());  // not the chosen one
  EXPECT_EQ(w.Lost({0x21}), std::vector<std::uint32_t>{2});
  EXPECT_FALSE(w.Gone(1));
}

TEST(AgentWriters, ATakingPartAgentNotSeenThatVanishesIsGoneOnceAnAnnouncedOneIsNot) {
  AgentWriters w(2);
  w.Announced(1, 0x11);
  w.Begin({1, 2});
  EXPECT_FALSE(w.Vanished(1));  // it has a chosen writer: its loss is Lost's
  EXPECT_FALSE(w.Gone(1));
  EXPECT_TRUE(w.Vanished(2));
  EXPECT_TRUE(w.Gone(2));
  EXPECT_FALSE(w.Vanished(2));  // once an episode
  w.Announced(2, 0x21);         // too late for this episode: not chosen
  EXPECT_TRUE(w.Lost({0x21}).empty());
  w.Begin({1, 2});
  EXPECT_FALSE(w.Gone(2));
}

}  // namespace
}  // namespace brids::coordinator
