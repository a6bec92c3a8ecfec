// EpisodeCollection on hand-worked cases: when an episode is complete, when its deadline
// gives up on a learner, and the reason every absent learner is given.
#include "coordinator/episode_collection.hpp"

#include <gtest/gtest.h>

namespace brids::coordinator {
namespace {

using namespace std::chrono_literals;
using Phase = EpisodeCollection::Phase;
const EpisodeCollection::TimePoint t0{};  // the final frame's arrival in these cases

agents::EpisodeStats StatsOf(std::uint32_t iterations) {
  agents::EpisodeStats s;
  for (std::uint32_t i = 0; i < iterations; ++i) s.Add(0.5);
  return s;
}

// Agents 1..3 all take part; a 10 s collection deadline, a 30 s stall deadline, START 5 s
// before the final frame.
EpisodeCollection ThreeAgents() { return EpisodeCollection(2, 3, {1, 2, 3}, {10s, 30s}, t0 - 5s); }

void Contribute(EpisodeCollection& c, std::uint32_t id, std::uint32_t iterations = 50) {
  c.Statistics(id, StatsOf(iterations));
  c.Table(id, agents::QTable(4, 2));
}

TEST(EpisodeCollection, RunsUntilTheFinalFrameWhateverElseIsInWhileFramesCome) {
  auto c = ThreeAgents();
  for (std::uint32_t id : {1u, 2u, 3u}) Contribute(c, id);
  EXPECT_EQ(c.Waiting(t0 - 5s),
            "Episode 2 is waiting for its final frame (no frame of it yet; 30.0 s left of "
            "runtime.frame_stall_timeout_s 30.0 s).");
  std::uint32_t frame = 0;
  for (auto t = t0; t < t0 + 1h; t += 20s) {  // a frame every 20 s: slow, never stalled
    c.Frame(frame++, t);
    EXPECT_EQ(c.Update(t + 19s), Phase::kRunning);
  }
  EXPECT_EQ(c.deadline(), t0 + 1h + 30s - 20s);  // the newest frame's + 30 s
  EXPECT_EQ(c.Waiting(t0 + 1h),
            "Episode 2 is waiting for its final frame (frame 179 is its newest; 10.0 s left of "
            "runtime.frame_stall_timeout_s 30.0 s).");
  c.FinalFrame({17, 40, 123.5}, t0 + 1h);
  EXPECT_EQ(c.Update(t0 + 1h), Phase::kComplete);
}

TEST(FrameStallClock, StallsAtTheTimeoutAfterTheStartOrTheNewestFrame) {
  FrameStallClock s(2s, t0);
  EXPECT_EQ(s.deadline(), t0 + 2s);
  EXPECT_FALSE(s.Stalled(t0 + 1999ms));
  EXPECT_TRUE(s.Stalled(t0 + 2s));  // no frame since the START
  FrameStallClock f(2s, t0);
  EXPECT_TRUE(f.Frame(0, t0 + 1s));
  EXPECT_FALSE(f.Stalled(t0 + 2500ms));  // frame 0 reset it
  EXPECT_TRUE(f.Frame(1, t0 + 2500ms));
  EXPECT_FALSE(f.Frame(1, t0 + 4s));  // written again: no progress
  EXPECT_FALSE(f.Frame(0, t0 + 4s));  // older: no progress
  EXPECT_EQ(f.newest(), 1u);
  EXPECT_FALSE(f.Stalled(t0 + 4499ms));
  EXPECT_TRUE(f.Stalled(t0 + 4500ms));  // 2 s after frame 1
}

TEST(FrameStallClock, NeverStallsWhileAnEStopIsEngagedAndRestartsOnItsRelease) {
  FrameStallClock s(2s, t0);
  s.Frame(0, t0);
  s.EStop(true, t0 + 1500ms);  // 1.5 s of the 2 s gone
  EXPECT_TRUE(s.estopped());
  EXPECT_FALSE(s.deadline().has_value());
  for (auto t = t0; t <= t0 + 24h; t += 1h) {
    s.EStop(true, t0 + 1500ms);  // still engaged on every wake
    EXPECT_FALSE(s.Stalled(t)) << "stalled under the e-stop";
  }
  s.EStop(false, t0 + 24h);  // released: the whole timeout again, not the 0.5 s left
  EXPECT_EQ(s.deadline(), t0 + 24h + 2s);
  EXPECT_FALSE(s.Stalled(t0 + 24h + 1999ms));
  EXPECT_TRUE(s.Stalled(t0 + 24h + 2s));
  s.EStop(false, t0 + 24h + 5s);  // a later "not engaged" does not restart it again
  EXPECT_TRUE(s.Stalled(t0 + 24h + 5s));
  s.Frame(1, t0 + 24h + 5s);  // a frame does
  EXPECT_FALSE(s.Stalled(t0 + 24h + 6s));
}

TEST(EpisodeCollection, AStalledEpisodeEndsWithEveryTakingPartLearnerAbsentForTheStall) {
  EpisodeCollection c(3, 3, {1, 2}, {10s, 30s}, t0);  // agent 3 down at START
  c.Frame(0, t0 + 1s);
  c.Frame(9, t0 + 2s);
  c.EStop(true, t0 + 3s);
  EXPECT_EQ(c.Update(t0 + 1h), Phase::kRunning);  // an hour under the e-stop
  EXPECT_FALSE(c.deadline().has_value());
  EXPECT_EQ(c.Waiting(t0 + 1h),
            "Episode 3 is waiting for its final frame (frame 9 is its newest; an e-stop is "
            "engaged, so runtime.frame_stall_timeout_s 30.0 s does not run).");
  c.EStop(false, t0 + 1h);
  Contribute(c, 1);  // (cannot happen before a final frame; not scored if it did)
  EXPECT_EQ(c.Update(t0 + 1h + 29s), Phase::kRunning);
  EXPECT_EQ(c.Update(t0 + 1h + 30s), Phase::kStalled);
  c.FinalFrame({std::nullopt, 60, 200.0}, t0 + 1h + 31s);  // too late: it stays stalled
  EXPECT_EQ(c.Update(t0 + 1h + 31s), Phase::kStalled);
  EXPECT_FALSE(c.outcome().has_value());
  EXPECT_FALSE(c.deadline().has_value());
  EXPECT_TRUE(c.Contributions().empty());
  const std::string stalled =
      "the episode stalled before its final frame (no new frame for 30.0 s, "
      "runtime.frame_stall_timeout_s), so no one is scored";
  EXPECT_EQ(c.Absent(),
            (std::vector<AbsentAgent>{
                {1, stalled},
                {2, stalled},
                {3, "it was down when the episode started (not listed in its START)"}}));
  const EpisodeRecord r = c.Record(5, "equal", {}, 0);
  EXPECT_EQ(r.iterations, 9u);  // the frames it got
  EXPECT_FALSE(r.arrival_iteration.has_value());
  EXPECT_TRUE(r.agents.empty());
  EXPECT_EQ(r.absent_agent_ids, (std::vector<std::uint32_t>{1, 2, 3}));
}

TEST(EpisodeCollection, TheFinalFrameEndsTheStallClock) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 60, 200.0}, t0);
  EXPECT_EQ(c.Update(t0 + 9s), Phase::kCollecting);  // 14 s after START: not stalled
  EXPECT_EQ(c.Update(t0 + 1h), Phase::kTimedOut);    // the collection's deadline, not a stall
}

TEST(EpisodeCollection, CompleteWhenEveryoneContributedNoAbsentees) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 60, 200.0}, t0);
  Contribute(c, 1);
  Contribute(c, 3);
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kCollecting);
  EXPECT_EQ(c.Waiting(t0 + 4s),
            "Episode 2 has its final frame and waits for agent 2's statistics and Q-table "
            "(6.0 s left of runtime.collect_timeout_s 10.0 s).");
  c.Statistics(2, StatsOf(60));
  EXPECT_EQ(c.Update(t0 + 2s), Phase::kCollecting);  // its table still out
  c.Table(2, agents::QTable(4, 2));
  EXPECT_EQ(c.Update(t0 + 3s), Phase::kComplete);
  EXPECT_TRUE(c.Absent().empty());
  const auto in = c.Contributions();
  ASSERT_EQ(in.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(in[i].agent_id, i + 1);  // id order
}

TEST(EpisodeCollection, DeadlineRecordsTheSilentLearnerAbsentWithTheReason) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 60, 200.0}, t0);
  Contribute(c, 1);
  Contribute(c, 2);
  c.Table(3, agents::QTable(4, 2));  // a table but never its statistics
  EXPECT_EQ(c.Update(t0 + 9999ms), Phase::kCollecting);
  EXPECT_EQ(c.Update(t0 + 10s), Phase::kTimedOut);
  EXPECT_EQ(c.Update(t0 + 10s), Phase::kTimedOut);  // final
  c.Statistics(3, StatsOf(60));                     // too late: the phase stays
  EXPECT_EQ(c.Update(t0 + 11s), Phase::kTimedOut);
  const auto in = c.Contributions();
  ASSERT_EQ(in.size(), 2u);
  EXPECT_EQ(in[1].agent_id, 2u);
}

TEST(EpisodeCollection, ReasonsNameWhatWasMissing) {
  EpisodeCollection c(4, 4, {1, 2, 3}, {2.5s, 30s}, t0);  // agent 4 down at START
  c.FinalFrame({std::nullopt, 60, 200.0}, t0);
  c.Table(1, agents::QTable(4, 2));  // no statistics
  c.Gone(2);                         // gone: not waited for
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kCollecting);
  EXPECT_EQ(c.Update(t0 + 2500ms), Phase::kTimedOut);
  EXPECT_EQ(c.Absent(),
            (std::vector<AbsentAgent>{
                {1, "no statistics within 2.5 s of the final frame (runtime.collect_timeout_s)"},
                {2,
                 "its process is gone (its statistics writer lost liveliness) before it sent "
                 "its statistics and Q-table"},
                {3,
                 "no statistics and Q-table within 2.5 s of the final frame "
                 "(runtime.collect_timeout_s)"},
                {4, "it was down when the episode started (not listed in its START)"}}));
  EXPECT_TRUE(c.Contributions().empty());
}

TEST(EpisodeCollection, GoneLearnersCompleteTheEpisodeAtOnce) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 60, 200.0}, t0);
  Contribute(c, 1);
  Contribute(c, 3);
  c.Gone(2);
  EXPECT_EQ(c.Update(t0), Phase::kComplete);
  EXPECT_EQ(c.Absent().size(), 1u);
  EXPECT_EQ(c.Absent()[0].agent_id, 2u);
}

TEST(EpisodeCollection, ALearnerThatNeverObservedIsAbsentAndOneThatPartlyDidIsScored) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 60, 200.0}, t0);
  Contribute(c, 1);
  c.Statistics(2, StatsOf(20), 40, "robot 2 was not observed on 40 of 60 frames");
  c.Table(2, agents::QTable(4, 2));
  c.Statistics(3, StatsOf(0), 60, "robot 3 was not observed on 60 of 60 frames");
  c.Table(3, agents::QTable(4, 2));
  EXPECT_EQ(c.Update(t0), Phase::kComplete);  // everyone answered
  EXPECT_EQ(c.Absent(), (std::vector<AbsentAgent>{
                            {3, "no observation: robot 3 was not observed on 60 of 60 frames"}}));
  const auto in = c.Contributions();
  ASSERT_EQ(in.size(), 2u);
  EXPECT_EQ(in[1].agent_id, 2u);

  // The record carries the partial learner's marking and the absent one's reason.
  EpisodeCoordinator::Outcome out;
  out.agents = {{1, in[0].stats, 0.9, 0.5}, {2, in[1].stats, 0.9, 0.5}};
  const EpisodeRecord r = c.Record(77, "score_weighted", out, 1);
  EXPECT_EQ(r.episode, 2u);
  EXPECT_EQ(r.seed, 77u);
  EXPECT_FALSE(r.arrival_iteration.has_value());
  EXPECT_EQ(r.iterations, 60u);
  EXPECT_EQ(r.interrupted_attempts, 1u);
  EXPECT_FALSE(r.shared);
  ASSERT_EQ(r.agents.size(), 2u);
  EXPECT_EQ(r.agents[0].unobserved_frames, 0u);
  EXPECT_EQ(r.agents[0].remark, "");
  EXPECT_EQ(r.agents[1].unobserved_frames, 40u);
  EXPECT_EQ(r.agents[1].remark, "robot 2 was not observed on 40 of 60 frames");
  EXPECT_EQ(r.absent_agent_ids, std::vector<std::uint32_t>{3});
  EXPECT_EQ(r.absent_reasons, std::vector<std::string>{
                                  "no observation: robot 3 was not observed on 60 of 60 frames"});
}

}  // namespace
}  // namespace brids::coordinator

namespace brids::coordinator {
namespace {

// Agents 1..3; agents 1 and 2 hosted by one process with sharing.partial_sums (one partial sum
// of their two tables), agent 3 on its own.
agents::PartialSum PartialOf12(std::uint32_t episode = 2) {
  const agents::QTable q(4, 2, 1.0);
  return agents::SumOf(agents::PartialKind::kEqual, episode, {{1, &q}, {2, &q}});
}

TEST(EpisodeCollectionPartials, APartialSumStandsForEachOfItsSourcesTables) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 50, 10.0}, t0);
  c.Statistics(1, StatsOf(50));
  c.Statistics(2, StatsOf(50));
  Contribute(c, 3);
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kCollecting);  // 1's and 2's tables are not in
  c.Partial(PartialOf12());
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kComplete);
  const auto in = c.Contributions();
  ASSERT_EQ(in.size(), 3u);
  EXPECT_EQ(in[0].table, nullptr);  // in the partial
  EXPECT_EQ(in[1].table, nullptr);
  EXPECT_NE(in[2].table, nullptr);  // its own
  ASSERT_EQ(c.Partials().size(), 1u);
  EXPECT_EQ(c.Partials()[0].source_ids, (std::vector<std::uint32_t>{1, 2}));
  EXPECT_TRUE(c.Absent().empty());
}

// The rule: a partial sum whose sources are not all scored is not used, and each of its
// sources without a table of its own is absent, with the source that broke it named.
TEST(EpisodeCollectionPartials, APartialWithASourceGoneIsDroppedAndItsOtherSourcesAreAbsent) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 50, 10.0}, t0);
  c.Statistics(1, StatsOf(50));
  c.Partial(PartialOf12());  // (agent 2's statistics never come: its process died)
  Contribute(c, 3);
  c.Gone(2);
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kComplete);  // not waiting for the gone one
  const auto in = c.Contributions();
  ASSERT_EQ(in.size(), 1u);
  EXPECT_EQ(in[0].agent_id, 3u);
  EXPECT_TRUE(c.Partials().empty());
  const auto absent = c.Absent();
  ASSERT_EQ(absent.size(), 2u);
  EXPECT_EQ(absent[0].agent_id, 1u);
  EXPECT_EQ(absent[0].reason,
            "its table came only in the partial sum of agents 1..2 (sharing.partial_sums), which "
            "also holds agent 2's, not scored this episode; a partial sum cannot be split");
  EXPECT_EQ(absent[1].agent_id, 2u);
  EXPECT_NE(absent[1].reason.find("its process is gone"), std::string::npos) << absent[1].reason;
}

TEST(EpisodeCollectionPartials, ASourceNotInTheStartOrUnobservedBreaksThePartialButNotOwnTables) {
  // Agent 2 was down at START (not taking part), yet a partial holds its table: not used.
  EpisodeCollection c(2, 3, {1, 3}, {10s, 30s}, t0 - 5s);
  c.FinalFrame({std::nullopt, 50, 10.0}, t0);
  c.Statistics(1, StatsOf(50));
  c.Table(1, agents::QTable(4, 2));  // 1 also sent its own table: that one is used
  c.Partial(PartialOf12());
  Contribute(c, 3);
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kComplete);
  const auto in = c.Contributions();
  ASSERT_EQ(in.size(), 2u);
  EXPECT_NE(in[0].table, nullptr);
  EXPECT_TRUE(c.Partials().empty());
  // A source that observed nothing: the partial cannot be used either.
  auto d = ThreeAgents();
  d.FinalFrame({std::nullopt, 50, 10.0}, t0);
  d.Statistics(1, StatsOf(50));
  d.Statistics(2, StatsOf(0), 50, "robot 2 was never seen");
  d.Partial(PartialOf12());
  Contribute(d, 3);
  EXPECT_EQ(d.Update(t0 + 1s), Phase::kComplete);
  EXPECT_TRUE(d.Partials().empty());
  const auto absent = d.Absent();
  ASSERT_EQ(absent.size(), 2u);
  EXPECT_NE(absent[0].reason.find("also holds agent 2's"), std::string::npos) << absent[0].reason;
  EXPECT_EQ(absent[1].reason, "no observation: robot 2 was never seen");
}

TEST(EpisodeCollectionPartials, AMissingPartialTimesOutLikeAMissingTable) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 50, 10.0}, t0);
  c.Statistics(1, StatsOf(50));
  c.Statistics(2, StatsOf(50));  // their host never sends the partial
  Contribute(c, 3);
  EXPECT_EQ(c.Update(t0 + 9s), Phase::kCollecting);
  EXPECT_EQ(c.Update(t0 + 10s), Phase::kTimedOut);
  ASSERT_EQ(c.Absent().size(), 2u);
  EXPECT_EQ(c.Absent()[0].reason,
            "no Q-table within 10.0 s of the final frame (runtime.collect_timeout_s)");
}

TEST(EpisodeCollectionPartials, ANewerPartialReplacesAnOverlappingOne) {
  auto c = ThreeAgents();
  c.FinalFrame({std::nullopt, 50, 10.0}, t0);
  for (std::uint32_t id : {1u, 2u, 3u}) c.Statistics(id, StatsOf(50));
  c.Partial(PartialOf12());
  const agents::QTable q(4, 2, 2.0);
  c.Partial(agents::SumOf(agents::PartialKind::kEqual, 2, {{2, &q}, {3, &q}}));
  // 1's table was only in the replaced partial: missing again until it comes.
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kCollecting);
  c.Table(1, agents::QTable(4, 2));
  EXPECT_EQ(c.Update(t0 + 1s), Phase::kComplete);
  ASSERT_EQ(c.Partials().size(), 1u);
  EXPECT_EQ(c.Partials()[0].source_ids, (std::vector<std::uint32_t>{2, 3}));
}

}  // namespace
}  // namespace brids::coordinator
