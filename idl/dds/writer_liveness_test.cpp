// WriterLiveness: only a key's own (labelled) writer counts for it, and a foreign writer with a
// higher ownership strength neither takes the key's instance at a filtered reader nor changes
// who is alive. In one process on private loopback domains 126 and 127.
#include "idl/dds/writer_liveness.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <set>

#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"

namespace brids::dds {
namespace {

using namespace std::chrono_literals;

QosOptions Labelled(std::int32_t strength, std::string label) {
  QosOptions o;
  o.ownership_strength = strength;
  o.user_data = std::move(label);
  return o;
}

wire::Action ActionFor(std::int32_t agent, std::int32_t index) {
  return {.agent_id = agent, .episode = 1, .frame = 0, .action_index = index};
}

TEST(WriterLiveness, AgentOfLabelIsTheInverseOfAgentLabel) {
  EXPECT_EQ(AgentOfLabel(AgentLabel(1)), 1);
  EXPECT_EQ(AgentOfLabel(AgentLabel(12)), 12);
  EXPECT_EQ(AgentOfLabel("agent 01"), std::nullopt);
  EXPECT_EQ(AgentOfLabel("agent +1"), std::nullopt);
  EXPECT_EQ(AgentOfLabel("agent "), std::nullopt);
  EXPECT_EQ(AgentOfLabel("agent 1x"), std::nullopt);
  EXPECT_EQ(AgentOfLabel("teleop"), std::nullopt);
  EXPECT_EQ(AgentOfLabel(""), std::nullopt);
}

// A process hosting several learners labels its one action writer with all of them, in one
// canonical form; anything else names no agent.
TEST(WriterLiveness, AgentsLabelNamesEveryIdOfTheSetInOneForm) {
  EXPECT_EQ(AgentsLabel({2}), AgentLabel(2));
  EXPECT_EQ(AgentsLabel({1, 2, 3}), "agents 1-3");
  EXPECT_EQ(AgentsLabel({1, 3, 5, 6, 7}), "agents 1+3+5-7");
  EXPECT_EQ(AgentsOfLabel("agents 1-3"), (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(AgentsOfLabel("agents 1+3+5-7"), (std::vector<std::int32_t>{1, 3, 5, 6, 7}));
  EXPECT_EQ(AgentsOfLabel(AgentLabel(4)), (std::vector<std::int32_t>{4}));
  for (const char* other : {"agents 1", "agents 1+2+3", "agents 3+1", "agents 1-1", "agents 3-1",
                            "agents 0-2", "agents -1-2", "agents 1-3+", "agents +1-3",
                            "agents 1,2", "agents ", "agents 1-2+2-3", "agent 1-3", "teleop", ""}) {
    EXPECT_TRUE(AgentsOfLabel(other).empty()) << other;
  }
}

// The one action writer of a process hosting agents 1 and 2 ("agents 1-2") acts for both and
// for no other agent: its sample for agent 3 is refused (kept for the log) like an intruder's,
// and it counts for the liveness of 1 and 2 only. Domain 185.
TEST(WriterLiveness, AHostWriterActsForItsSetOfAgentsOnly) {
  Domain domain(185, CycloneXml(config::Network()));
  Participant participant(domain, "writer-liveness-host-test");
  WriterLiveness live(1, 3);
  const dds_topic_filter filter = live.FilterFor<wire::Action, &brids_wire_Action::agent_id>();
  Reader<wire::Action> reader(participant, kActionTopic, {}, &filter);
  std::optional<Writer<wire::Action>> host(std::in_place, participant, kActionTopic,
                                           Labelled(kLearnerStrength, AgentsLabel({1, 2})));
  ASSERT_TRUE(reader.WaitForWriters(1, In(10s)));
  live.Update(reader);
  const auto h = host->instance_handle();
  EXPECT_TRUE(live.Owns(h, 1) && live.Owns(h, 2));
  EXPECT_FALSE(live.Owns(h, 3));
  EXPECT_EQ(live.KeyOf(h), std::nullopt);  // not the writer of one key
  EXPECT_EQ(live.WritersOf(1), std::vector<dds_instance_handle_t>{h});
  EXPECT_EQ(live.WritersOf(2), std::vector<dds_instance_handle_t>{h});
  EXPECT_TRUE(live.WritersOf(3).empty());
  EXPECT_TRUE(live.AnyAlive(1) && live.AnyAlive(2));
  EXPECT_FALSE(live.AnyAlive(3));
  EXPECT_EQ(live.foreign_count(), 0u);

  host->Write(ActionFor(3, 5));
  host->Write(ActionFor(1, 1));
  host->Write(ActionFor(2, 2));
  std::set<std::int32_t> agents;
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        for (auto& s : reader.Take()) {
          if (s.info.valid) agents.insert(s.data.agent_id);
        }
        return agents.size() >= 2;
      },
      In(10s), 5ms));
  EXPECT_EQ(agents, (std::set<std::int32_t>{1, 2}));
  const auto refused = live.TakeRefused<wire::Action>();
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].publication, h);
  EXPECT_EQ(refused[0].data.agent_id, 3);

  host.reset();  // the process dies: both its agents lose their writer
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        live.Update(reader);
        return !live.AnyAlive(1) && !live.AnyAlive(2);
      },
      In(10s), 5ms));
}

// The intruder (no label, strength 1000) writes for agents 1 and 2 before and after their own
// writers (strength 10): a filtered reader takes every own sample and none of the intruder's
// (they are kept as refused), and the intruder leaving changes nobody's liveness; an own writer
// leaving makes its agent not alive.
TEST(WriterLiveness, ForeignWriterNeitherTakesAnInstanceNorChangesWhoIsAlive) {
  Domain domain(127, CycloneXml(config::Network()));
  Participant participant(domain, "writer-liveness-test");
  WriterLiveness live(1, 3);
  const dds_topic_filter filter = live.FilterFor<wire::Action, &brids_wire_Action::agent_id>();
  Reader<wire::Action> reader(participant, kActionTopic, {}, &filter);
  std::optional<Writer<wire::Action>> agent1(std::in_place, participant, kActionTopic,
                                             Labelled(kLearnerStrength, AgentLabel(1)));
  Writer<wire::Action> agent2(participant, kActionTopic, Labelled(kLearnerStrength, AgentLabel(2)));
  std::optional<Writer<wire::Action>> intruder(std::in_place, participant, kActionTopic,
                                               Labelled(1000, ""));
  // Labelled as agent 1, writing for agent 2: foreign to agent 2.
  Writer<wire::Action> mislabelled(participant, kActionTopic,
                                   Labelled(kLearnerStrength, AgentLabel(1)));
  ASSERT_TRUE(reader.WaitForWriters(4, In(10s)));
  live.Update(reader);
  const auto h1 = agent1->instance_handle();
  const auto h2 = agent2.instance_handle();
  const auto hi = intruder->instance_handle();
  EXPECT_EQ(live.KeyOf(h1), 1);
  EXPECT_EQ(live.KeyOf(h2), 2);
  EXPECT_EQ(live.KeyOf(hi), std::nullopt);
  EXPECT_EQ(live.foreign_count(), 1u);
  EXPECT_EQ(live.WritersOf(1).size(), 2u);  // agent1 and the mislabelled one
  EXPECT_TRUE(live.AnyAlive(1) && live.AnyAlive(2));
  EXPECT_FALSE(live.AnyAlive(3));  // no writer of its own yet

  intruder->Write(ActionFor(1, 7));
  intruder->Write(ActionFor(2, 7));
  mislabelled.Write(ActionFor(2, 6));
  agent1->Write(ActionFor(1, 1));
  agent2.Write(ActionFor(2, 2));
  intruder->Write(ActionFor(1, 7));
  agent1->Write(ActionFor(1, 3));
  // Agent 1's newest (3) and agent 2's (2) arrive (keep-last 1: agent 1's first may be
  // replaced by its second before it is taken).
  std::vector<Sample<wire::Action>> got;
  std::set<std::int32_t> indices;
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        for (auto& s : reader.Take()) {
          if (!s.info.valid) continue;
          got.push_back(s);
          indices.insert(s.data.action_index);
        }
        return indices.count(2) == 1 && indices.count(3) == 1;
      },
      In(10s), 5ms))
      << got.size() << " samples";
  for (const auto& s : got) {
    EXPECT_TRUE(s.info.publication == h1 || s.info.publication == h2) << s.info.publication;
    EXPECT_EQ(live.KeyOf(s.info.publication), s.data.agent_id);
  }
  EXPECT_EQ(indices.count(7), 0u);
  EXPECT_EQ(indices.count(6), 0u);
  std::uint64_t dropped = 99;
  const auto refused = live.TakeRefused<wire::Action>(&dropped);
  ASSERT_EQ(refused.size(), 4u);
  EXPECT_EQ(dropped, 0u);
  EXPECT_EQ(refused[0].publication, hi);
  EXPECT_EQ(refused[0].data.agent_id, 1);
  EXPECT_EQ(refused[2].publication, mislabelled.instance_handle());
  EXPECT_EQ(refused[2].data.action_index, 6);
  EXPECT_TRUE(live.TakeRefused<wire::Action>().empty());

  // The intruder leaves: nobody's liveness changes.
  intruder.reset();
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        live.Update(reader);
        return live.foreign_count() == 0;
      },
      In(10s), 5ms));
  EXPECT_TRUE(live.AnyAlive(1));
  EXPECT_TRUE(live.AnyAlive(2));
  EXPECT_FALSE(live.Alive(hi));
  // Agent 1's own writer leaves (its mislabelled namesake stays alive: a second process with
  // the same id counts as agent 1's own); agent 2 stays alive.
  agent1.reset();
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        live.Update(reader);
        return !live.Alive(h1);
      },
      In(10s), 5ms));
  EXPECT_TRUE(live.AnyAlive(2));
  EXPECT_EQ(live.KeyOf(h1), 1);  // still known as agent 1's (dead) writer
}

// Without the filter the intruder takes agent 1's instance and the agent's own samples are
// dropped inside Cyclone: what the filter is for (and why the lockstep stalled).
TEST(WriterLiveness, WithoutTheFilterAStrongerForeignWriterSilencesTheAgent) {
  Domain domain(126, CycloneXml(config::Network()));
  Participant participant(domain, "writer-liveness-test");
  Reader<wire::Action> reader(participant, kActionTopic);
  Writer<wire::Action> agent1(participant, kActionTopic, Labelled(kLearnerStrength, AgentLabel(1)));
  Writer<wire::Action> intruder(participant, kActionTopic, Labelled(1000, ""));
  ASSERT_TRUE(reader.WaitForWriters(2, In(10s)));
  intruder.Write(ActionFor(1, 7));
  ASSERT_TRUE(reader.WaitFor([](const wire::Action& a) { return a.action_index == 7; }, In(10s)));
  agent1.Write(ActionFor(1, 1));
  // The writer's sample is acknowledged (delivered) but not stored at the reader.
  ASSERT_TRUE(agent1.WaitForAcks(In(10s)));
  EXPECT_FALSE(
      reader.WaitFor([](const wire::Action& a) { return a.action_index == 1; }, In(300ms)));
}

}  // namespace
}  // namespace brids::dds

namespace brids::dds {
namespace {

// The writers known from their samples (the agent's view of the frame writers): a writer that
// wrote is noted once, and when it leaves it is lost once; one that never wrote is not lost.
// Domain 143.
TEST(WriterLiveness, WritersKnownFromTheirSamplesAreLostOnceWhenTheyLeave) {
  Domain domain(143, CycloneXml(config::Network()));
  Participant participant(domain, "writer-liveness-wrote-test");
  WriterLiveness live;
  Reader<wire::Frame> reader(participant, kFrameTopic);
  std::optional<Writer<wire::Frame>> first(std::in_place, participant, kFrameTopic);
  std::optional<Writer<wire::Frame>> silent(std::in_place, participant, kFrameTopic);
  Writer<wire::Frame> second(participant, kFrameTopic);
  ASSERT_TRUE(reader.WaitForWriters(3, In(10s)));
  std::set<dds_instance_handle_t> noted;
  const auto note = [&](std::size_t count) {  // one instance, keep-last 1: taken one by one
    return internal::PollUntil(
        [&] {
          for (const auto& s : reader.Take()) {
            if (s.info.valid && live.Wrote(s.info.publication)) noted.insert(s.info.publication);
          }
          return noted.size() == count;
        },
        In(10s), 2ms);
  };
  first->Write({.episode = 1, .number = 0});
  ASSERT_TRUE(note(1));
  second.Write({.episode = 1, .number = 1});
  ASSERT_TRUE(note(2));
  EXPECT_FALSE(live.Wrote(first->instance_handle()));  // known already
  live.Update(reader);
  EXPECT_TRUE(live.TakeLost().empty());
  EXPECT_EQ(live.written_alive(), 2u);
  const auto h = first->instance_handle();
  first.reset();
  silent.reset();
  std::vector<dds_instance_handle_t> lost;
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        live.Update(reader);
        for (auto l : live.TakeLost()) lost.push_back(l);
        return !lost.empty();
      },
      In(10s), 2ms));
  EXPECT_EQ(lost, std::vector<dds_instance_handle_t>{h});  // not the one that never wrote
  live.Update(reader);
  EXPECT_TRUE(live.TakeLost().empty());  // once
  EXPECT_EQ(live.written_alive(), 1u);
  EXPECT_TRUE(live.Alive(second.instance_handle()));
}

}  // namespace
}  // namespace brids::dds
