// Unit tests of the typed DDS layer, in one process on private domains (ids 200..219 are
// reserved for these tests), loopback-only.
#include "idl/dds/entities.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <thread>

#include "idl/dds/cyclone_xml.hpp"

namespace brids::dds {
namespace {

using namespace std::chrono_literals;

// A private domain and one participant per test.
class Bus {
 public:
  explicit Bus(std::uint32_t domain_id)
      : domain_(domain_id, CycloneXml(config::Network())), participant_(domain_, "unit-test") {}
  const Participant& participant() const { return participant_; }
  const Domain& domain() const { return domain_; }

 private:
  Domain domain_;
  Participant participant_;
};

// Non-default values in every member, sequences longer than any default buffer.
template <typename T>
T MakeSample();

template <>
wire::Pose MakeSample() {
  return {7,         wire::EntityKind::kInsect,  12.5, -3.25, 1.5, 4, 99,
          123456789, wire::PoseSource::kTracker, 0.75};
}
template <>
wire::Frame MakeSample() {
  return {3, 42, 987654321, 4, true, false};
}
template <>
wire::Action MakeSample() {
  return {2, 5, 17, 6, 1500.0, 1000.0, {true, false, true, false, true}, 55};
}
template <>
wire::EStop MakeSample() {
  return {9, true, "operator pressed the red button", 77};
}
template <>
wire::EpisodeControl MakeSample() {
  return {8, wire::EpisodePhase::kAbort, 0xFFFFFFFFFFull, "score_weighted", 66, {1, 3}};
}
template <>
wire::OperatorCommand MakeSample() {
  return {wire::OperatorCommandKind::kClearEstop, 4, 11};
}
template <>
wire::EpisodeStats MakeSample() {
  return {3, 2, 500, 0.25, 0.6, 0.4, 125.0, 200.0, 162.5, -37.5};
}
template <>
wire::QTable MakeSample() {
  wire::QTable t{1, 4, 640, 9, {}, {}};
  for (std::uint32_t i = 0; i < 640 * 9; ++i) {
    t.values.push_back(0.001 * i - 1.0);
    t.visits.push_back(i * 3);
  }
  return t;
}
template <>
wire::MergedQTable MakeSample() {
  wire::MergedQTable t{2, 4, "wss", {1, 2, 3}, {0.2, 0.3, 0.5}, 640, 8, {}};
  for (std::uint32_t i = 0; i < 640 * 8; ++i) t.values.push_back(-0.5 * i);
  return t;
}
template <>
wire::EpisodeRecord MakeSample() {
  return {6,       true, 213, 500, 310.5, {1, 2, 3}, {{1, 0.9, 0.5}, {2, 0.1, 0.2}, {3, 0.5, 0.3}},
          "equal", 42,   {4}, 1};
}
template <>
wire::Telemetry MakeSample() {
  return {5, wire::LinkState::kDegraded, 12.5, 3.7, {1, 2, 3, 4, 5, 6, 7, 65535}, -32768, 70000, 5};
}

template <typename T>
struct Case;
#define BRIDS_CASE(Type, Topic, Domain)             \
  template <>                                       \
  struct Case<wire::Type> {                         \
    static constexpr auto topic = Topic;            \
    static constexpr std::uint32_t domain = Domain; \
  }
BRIDS_CASE(Pose, kPoseTopic, 200);
BRIDS_CASE(Frame, kFrameTopic, 201);
BRIDS_CASE(Action, kActionTopic, 202);
BRIDS_CASE(EStop, kEStopTopic, 203);
BRIDS_CASE(EpisodeControl, kEpisodeTopic, 204);
BRIDS_CASE(OperatorCommand, kOperatorTopic, 205);
BRIDS_CASE(EpisodeStats, kEpisodeStatsTopic, 206);
BRIDS_CASE(QTable, kQTableTopic, 207);
BRIDS_CASE(MergedQTable, kMergedQTableTopic, 208);
BRIDS_CASE(EpisodeRecord, kEpisodeRecordTopic, 209);
BRIDS_CASE(Telemetry, kTelemetryTopic, 210);
#undef BRIDS_CASE

template <typename T>
class RoundTrip : public ::testing::Test {};
using AllTypes =
    ::testing::Types<wire::Pose, wire::Frame, wire::Action, wire::EStop, wire::EpisodeControl,
                     wire::OperatorCommand, wire::EpisodeStats, wire::QTable, wire::MergedQTable,
                     wire::EpisodeRecord, wire::Telemetry>;
TYPED_TEST_SUITE(RoundTrip, AllTypes);

TYPED_TEST(RoundTrip, EveryMemberSurvivesWriteAndTake) {
  using T = TypeParam;
  Bus bus(Case<T>::domain);
  Reader<T> reader(bus.participant(), Case<T>::topic);
  Writer<T> writer(bus.participant(), Case<T>::topic);
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  const T sent = MakeSample<T>();
  writer.Write(sent);
  ASSERT_TRUE(reader.WaitForData(In(5s)));
  const auto samples = reader.Take();
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_TRUE(samples[0].info.valid);
  EXPECT_EQ(samples[0].info.instance_state, InstanceState::kAlive);
  EXPECT_EQ(samples[0].info.publication, writer.instance_handle());
  EXPECT_EQ(samples[0].data, sent);
  EXPECT_TRUE(reader.Take().empty()) << "Take removes what it returned";
}

TEST(Sequences, LargeQTableIsNotTruncated) {
  Bus bus(211);
  Reader<wire::QTable> reader(bus.participant(), kQTableTopic);
  Writer<wire::QTable> writer(bus.participant(), kQTableTopic);
  wire::QTable big{1, 0, 10000, 20, {}, {}};
  big.values.resize(200000, 0.5);
  big.values.back() = 7.0;
  big.visits.resize(200000, 1);
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write(big);
  const auto got = reader.WaitFor([](const wire::QTable&) { return true; }, In(5s));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->values.size(), 200000u);
  EXPECT_EQ(got->values.back(), 7.0);
  EXPECT_EQ(*got, big);
}

TEST(Reader, ReadKeepsSamplesTakeRemovesThem) {
  Bus bus(212);
  Reader<wire::EpisodeStats> reader(bus.participant(), kEpisodeStatsTopic);
  Writer<wire::EpisodeStats> writer(bus.participant(), kEpisodeStatsTopic);
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  for (int id = 1; id <= 3; ++id) writer.Write({.agent_id = id, .episode = 1});
  ASSERT_TRUE(reader.WaitFor([](const wire::EpisodeStats&) { return false; }, In(300ms)) ==
              std::nullopt);
  // WaitFor took and dropped them (predicate false): nothing left.
  EXPECT_TRUE(reader.Read().empty());
  for (int id = 1; id <= 3; ++id) writer.Write({.agent_id = id, .episode = 2});
  ASSERT_TRUE(internal::PollUntil([&] { return reader.Read().size() == 3; }, In(5s), 5ms));
  EXPECT_EQ(reader.Read().size(), 3u) << "Read is not destructive";
  EXPECT_EQ(reader.Take().size(), 3u);
  EXPECT_TRUE(reader.Read().empty());
}

TEST(Reader, WaitForDataTimesOutAtTheDeadline) {
  Bus bus(213);
  Reader<wire::Frame> reader(bus.participant(), kFrameTopic);
  const auto start = Clock::now();
  EXPECT_FALSE(reader.WaitForData(In(300ms)));
  const auto waited = Clock::now() - start;
  EXPECT_GE(waited, 290ms);
  EXPECT_LT(waited, 2s);
  const auto start2 = Clock::now();
  EXPECT_FALSE(reader.WaitFor([](const wire::Frame&) { return true; }, In(200ms)));
  EXPECT_GE(Clock::now() - start2, 190ms);
}

TEST(WaitSet, GuardConditionWakesAWaiter) {
  Bus bus(214);
  Reader<wire::Frame> reader(bus.participant(), kFrameTopic);
  GuardCondition guard(bus.participant());
  WaitSet waitset(bus.participant());
  waitset.AttachData(reader);
  waitset.Attach(guard);
  EXPECT_FALSE(waitset.Wait(In(100ms)));
  std::thread trigger([&] {
    std::this_thread::sleep_for(50ms);
    guard.Trigger();
  });
  const auto start = Clock::now();
  EXPECT_TRUE(waitset.Wait(In(10s)));
  EXPECT_LT(Clock::now() - start, 5s);
  EXPECT_TRUE(guard.triggered());
  trigger.join();
}

TEST(Durability, LateJoinerGetsLatchedMergedTable) {
  Bus bus(215);
  Writer<wire::MergedQTable> writer(bus.participant(), kMergedQTableTopic);
  const auto first = MakeSample<wire::MergedQTable>();
  auto second = first;
  second.target_agent_id = 3;
  writer.Write(first);
  writer.Write(second);
  Reader<wire::MergedQTable> late(bus.participant(), kMergedQTableTopic);
  ASSERT_TRUE(internal::PollUntil([&] { return late.Read().size() == 2; }, In(5s), 5ms));
  const auto got = late.Take();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].data.target_agent_id + got[1].data.target_agent_id,
            first.target_agent_id + second.target_agent_id);
}

// brids/episode has one instance: a reader keeps an ABORT and the START written right after
// it (both taken, in order: a node that takes them late still sees the abort), while a late
// joiner is handed only the current command.
TEST(Durability, ControlReaderKeepsCommandsInOrderLateJoinerGetsTheCurrentOne) {
  Bus bus(220);
  Writer<wire::EpisodeControl> writer(bus.participant(), kEpisodeTopic);
  Reader<wire::EpisodeControl> reader(bus.participant(), kEpisodeTopic);
  ASSERT_TRUE(writer.WaitForReaders(1, In(10s)));
  const auto command = [](wire::EpisodePhase phase) {
    wire::EpisodeControl c;
    c.episode = 4;
    c.phase = phase;
    return c;
  };
  writer.Write(command(wire::EpisodePhase::kAbort));
  writer.Write(command(wire::EpisodePhase::kStart));
  ASSERT_TRUE(writer.WaitForAcks(In(10s)));
  const auto got = reader.Take();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].data.phase, wire::EpisodePhase::kAbort);
  EXPECT_EQ(got[1].data.phase, wire::EpisodePhase::kStart);
  Reader<wire::EpisodeControl> late(bus.participant(), kEpisodeTopic);
  ASSERT_TRUE(internal::PollUntil([&] { return !late.Read().empty(); }, In(5s), 5ms));
  const auto handed = late.Take();
  ASSERT_EQ(handed.size(), 1u);
  EXPECT_EQ(handed[0].data.phase, wire::EpisodePhase::kStart);
}

TEST(Ownership, StrongestActionWriterWins) {
  Bus bus(216);
  Reader<wire::Action> reader(bus.participant(), kActionTopic);
  QosOptions weak_options;
  weak_options.ownership_strength = 1;
  QosOptions strong_options;
  strong_options.ownership_strength = 10;
  Writer<wire::Action> weak(bus.participant(), kActionTopic, weak_options);
  Writer<wire::Action> strong(bus.participant(), kActionTopic, strong_options);
  ASSERT_TRUE(weak.WaitForReaders(1, In(5s)));
  ASSERT_TRUE(strong.WaitForReaders(1, In(5s)));
  strong.Write({.agent_id = 2, .frame = 1, .action_index = 5});
  ASSERT_TRUE(reader.WaitForData(In(5s)));
  reader.Take();
  weak.Write({.agent_id = 2, .frame = 2, .action_index = 1});
  strong.Write({.agent_id = 2, .frame = 3, .action_index = 4});
  const auto got = reader.WaitFor([](const wire::Action& a) { return a.frame == 3; }, In(5s));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->action_index, 4);
  EXPECT_TRUE(reader.Take().empty());
}

TEST(Lifecycle, DestroyedWriterDisposesItsInstances) {
  Bus bus(217);
  Reader<wire::Pose> reader(bus.participant(), kPoseTopic);
  {
    Writer<wire::Pose> writer(bus.participant(), kPoseTopic);
    ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
    writer.Write({.entity_id = 4});
    ASSERT_TRUE(reader.WaitForData(In(5s)));
    reader.Take();
  }
  bool disposed = false;
  ASSERT_TRUE(internal::PollUntil(
      [&] {
        for (const auto& s : reader.Take()) {
          if (s.info.instance_state == InstanceState::kDisposed) {
            disposed = !s.info.valid && s.data.entity_id == 4;
          }
        }
        return disposed;
      },
      In(5s), 5ms));
}

TEST(Domain, GeneratedXmlWinsOverCycloneddsUri) {
  ASSERT_EQ(setenv("CYCLONEDDS_URI", "<CycloneDDS><Domain><Bogus", 1), 0);
  Bus bus(218);
  unsetenv("CYCLONEDDS_URI");
  Reader<wire::Frame> reader(bus.participant(), kFrameTopic);
  Writer<wire::Frame> writer(bus.participant(), kFrameTopic);
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write({.number = 5});
  EXPECT_TRUE(reader.WaitFor([](const wire::Frame& f) { return f.number == 5; }, In(5s)));
}

TEST(Domain, SecondDomainWithSameIdIsAnErrorNotACrash) {
  Bus bus(219);
  try {
    Domain again(219, CycloneXml(config::Network()));
    FAIL() << "a second domain 219 was created";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("domain 219"), std::string::npos) << e.what();
  }
}

// The profiles of qos_profiles.hpp's table, checked on the built QoS.
struct Expected {
  QosProfile profile;
  dds_reliability_kind_t reliability;
  int32_t depth;
  dds_durability_kind_t durability;
  dds_ownership_kind_t ownership;
};

TEST(QosProfiles, MatchTheTable) {
  const Expected table[] = {
      {QosProfile::kPose, DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_VOLATILE,
       DDS_OWNERSHIP_SHARED},
      {QosProfile::kFrame, DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_VOLATILE,
       DDS_OWNERSHIP_SHARED},
      {QosProfile::kTruth, DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_VOLATILE,
       DDS_OWNERSHIP_SHARED},
      {QosProfile::kAction, DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_VOLATILE,
       DDS_OWNERSHIP_EXCLUSIVE},
      {QosProfile::kControl, DDS_RELIABILITY_RELIABLE, kControlReaderDepth,
       DDS_DURABILITY_TRANSIENT_LOCAL, DDS_OWNERSHIP_SHARED},
      {QosProfile::kCommand, DDS_RELIABILITY_RELIABLE, 16, DDS_DURABILITY_VOLATILE,
       DDS_OWNERSHIP_SHARED},
      {QosProfile::kLatched, DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_TRANSIENT_LOCAL,
       DDS_OWNERSHIP_SHARED},
      {QosProfile::kTelemetry, DDS_RELIABILITY_BEST_EFFORT, 1, DDS_DURABILITY_VOLATILE,
       DDS_OWNERSHIP_SHARED},
  };
  for (const auto& e : table) {
    SCOPED_TRACE(std::string(ProfileName(e.profile)));
    QosOptions options;
    options.liveliness_lease = 1500ms;
    options.deadline = 250ms;
    options.ownership_strength = 7;
    const Qos qos = MakeQos(e.profile, options);
    dds_reliability_kind_t reliability{};
    dds_duration_t blocking = 0;
    ASSERT_TRUE(dds_qget_reliability(qos.get(), &reliability, &blocking));
    EXPECT_EQ(reliability, e.reliability);
    dds_history_kind_t history{};
    int32_t depth = 0;
    ASSERT_TRUE(dds_qget_history(qos.get(), &history, &depth));
    EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
    EXPECT_EQ(depth, e.depth);
    dds_durability_kind_t durability{};
    ASSERT_TRUE(dds_qget_durability(qos.get(), &durability));
    EXPECT_EQ(durability, e.durability);
    dds_ownership_kind_t ownership = DDS_OWNERSHIP_SHARED;
    dds_qget_ownership(qos.get(), &ownership);
    EXPECT_EQ(ownership, e.ownership);
    if (e.ownership == DDS_OWNERSHIP_EXCLUSIVE) {
      int32_t strength = 0;
      ASSERT_TRUE(dds_qget_ownership_strength(qos.get(), &strength));
      EXPECT_EQ(strength, 7);
    }
    dds_liveliness_kind_t liveliness{};
    dds_duration_t lease = 0;
    ASSERT_TRUE(dds_qget_liveliness(qos.get(), &liveliness, &lease));
    EXPECT_EQ(liveliness, DDS_LIVELINESS_AUTOMATIC);
    EXPECT_EQ(lease, DDS_MSECS(1500));
    dds_duration_t deadline = DDS_INFINITY;
    const bool has_deadline = dds_qget_deadline(qos.get(), &deadline);
    if (e.profile == QosProfile::kPose) {
      ASSERT_TRUE(has_deadline);
      EXPECT_EQ(deadline, DDS_MSECS(250));
    } else {
      EXPECT_TRUE(!has_deadline || deadline == DDS_INFINITY);
    }
  }
}

TEST(QosProfiles, PoseHasNoDeadlineByDefault) {
  const Qos qos = MakeQos(QosProfile::kPose);
  dds_duration_t deadline = DDS_INFINITY;
  EXPECT_TRUE(!dds_qget_deadline(qos.get(), &deadline) || deadline == DDS_INFINITY);
}

TEST(Shape, QTableShapeErrorsNameTheProblem) {
  wire::QTable t = MakeSample<wire::QTable>();
  EXPECT_EQ(wire::ShapeError(t), "");
  t.values.pop_back();
  EXPECT_NE(wire::ShapeError(t).find("values has 5759"), std::string::npos) << wire::ShapeError(t);
  wire::MergedQTable m = MakeSample<wire::MergedQTable>();
  EXPECT_EQ(wire::ShapeError(m), "");
  m.weights.pop_back();
  EXPECT_NE(wire::ShapeError(m).find("weights"), std::string::npos);
}

TEST(WriterOptions, DepthPerProfile) {
  EXPECT_EQ(WriterOptions(QosProfile::kPose, {}).history_depth, kWriterHistoryDepth);
  EXPECT_EQ(WriterOptions(QosProfile::kAction, {}).history_depth, kWriterHistoryDepth);
  EXPECT_EQ(WriterOptions(QosProfile::kLatched, {}).history_depth, kLatchedWriterHistoryDepth);
  EXPECT_EQ(WriterOptions(QosProfile::kControl, {}).history_depth, 1);  // readers keep 16
  QosOptions asked;
  asked.history_depth = 3;
  EXPECT_EQ(WriterOptions(QosProfile::kLatched, asked).history_depth, 3);
}

TEST(MergedTable, TheSharedTargetIsTheTableOfEachSource) {
  wire::MergedQTable own;
  own.target_agent_id = 2;
  own.source_ids = {1, 2, 3};
  EXPECT_TRUE(wire::IsMergedTableOf(own, 2));
  EXPECT_FALSE(wire::IsMergedTableOf(own, 1));
  wire::MergedQTable shared = own;
  shared.target_agent_id = wire::kSharedMergeTarget;
  shared.source_ids = {1, 3};
  EXPECT_TRUE(wire::IsMergedTableOf(shared, 1));
  EXPECT_TRUE(wire::IsMergedTableOf(shared, 3));
  EXPECT_FALSE(wire::IsMergedTableOf(shared, 2));  // absent from that episode
}

}  // namespace
}  // namespace brids::dds
