// The converter of old protobuf session logs: a log written here field by field with the
// protobuf classes of idl/record/log.proto (not the converter's reflection code), with a torn
// last frame, converts to a recording that ReadSession decodes to the values written.
#include "deploy/recorder/legacy_log.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "deploy/recorder/session_test_values.hpp"
#include "idl/record/durable_file.hpp"
#include "idl/record/log.pb.h"

namespace brids::record {
namespace {

LogRecord Record(std::uint32_t topic, std::int64_t t) {
  LogRecord r;
  r.set_topic(topic);
  r.set_receive_unix_ns(t);
  r.set_elapsed_ns(t - 1000);
  r.set_source_timestamp_ns(t - 7);
  return r;
}

// An old log of topics brids/pose, brids/estop, brids/qtable, brids/episode_record and
// brids/retired (not a topic any more); returns its bytes.
std::string OldLog() {
  LogHeader h;
  h.set_format_version(1);
  h.set_wire_schema_version(5);
  h.set_start_unix_ns(1'600'000'000'000'000'000);
  h.set_config_file("deploy/config/sim_local.pbtxt");
  h.set_config_text("episode { iterations: 40 }\n");
  h.set_domain_id(80);
  h.set_node_name("recorder");
  for (const auto& [name, type] :
       std::vector<std::pair<std::string, std::string>>{{"brids/pose", "pose"},
                                                        {"brids/estop", "estop"},
                                                        {"brids/qtable", "qtable"},
                                                        {"brids/episode_record", "episode_record"},
                                                        {"brids/retired", "pose"}}) {
    auto* t = h.add_topics();
    t->set_name(name);
    t->set_type(type);
  }
  std::string out = "BRIDSLOG" + FrameBytes(h.SerializeAsString());
  for (int i = 0; i < 3; ++i) {
    LogRecord r = Record(0, 5000 + i);
    auto* p = r.mutable_pose();
    p->set_entity_id(i == 2 ? 100 : i + 1);  // 100: the beetle's id before wire schema 8
    p->set_kind(1);  // EntityKind INSECT
    p->set_x_mm(100.5 + i);
    p->set_y_mm(-20.25);
    p->set_theta_rad(0.125 * i);
    p->set_episode(2);
    p->set_frame(static_cast<std::uint32_t>(i));
    p->set_stamp_ns(77);
    // 'source' and 'quality' not set: a log of an older schema keeps the IDL defaults
    out += FrameBytes(r.SerializeAsString());
  }
  LogRecord e = Record(1, 6000);
  e.mutable_estop()->set_source_id(4);
  e.mutable_estop()->set_engaged(true);
  e.mutable_estop()->set_reason("bumper, left");
  out += FrameBytes(e.SerializeAsString());
  LogRecord q = Record(2, 6001);
  q.mutable_qtable()->set_agent_id(2);
  q.mutable_qtable()->set_n_states(2);
  q.mutable_qtable()->set_n_actions(2);
  for (double v : {0.5, -1.5, 2.25, 3.0}) q.mutable_qtable()->add_values(v);
  for (std::uint32_t v : {1u, 2u, 3u, 4u}) q.mutable_qtable()->add_visits(v);
  out += FrameBytes(q.SerializeAsString());
  LogRecord er = Record(3, 6002);
  auto* rec = er.mutable_episode_record();
  rec->set_episode(2);
  rec->set_arrived(true);
  rec->set_arrival_frame(31);
  rec->set_strategy("score_weighted");
  rec->set_seed(18446744073709551615ULL);
  for (int id : {1, 2}) {
    auto* s = rec->add_scores();
    s->set_agent_id(id);
    s->set_score(0.5 * id);
    s->set_weight(0.25 * id);
  }
  rec->add_absent_reasons("agent 3: gone");
  out += FrameBytes(er.SerializeAsString());
  LogRecord retired = Record(4, 6003);
  retired.mutable_pose()->set_entity_id(9);
  out += FrameBytes(retired.SerializeAsString());
  LogRecord torn = Record(0, 7000);
  torn.mutable_pose()->set_entity_id(5);
  const std::string last = FrameBytes(torn.SerializeAsString());
  return out + last.substr(0, last.size() - 3);  // the recorder was killed mid-write
}

TEST(LegacyLog, ConvertsToARecordingOfTheSameValues) {
  const auto dir = test::TestDir("legacy_convert");
  std::ofstream(dir / "old.log", std::ios::binary) << OldLog();
  const LegacyLog log = ReadLegacyLog(dir / "old.log");
  ASSERT_EQ(log.samples.size(), 7u);
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_NE(log.warnings[0].find((dir / "old.log").string() + ": offset "), std::string::npos);
  const ConvertResult r = ConvertLegacyLog(log, dir / "old.log", dir / "new.mcap");
  EXPECT_EQ(r.messages, 6u);  // brids/retired is not a topic of this build
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[1].find("topic brids/retired is not a BRIDS topic"), std::string::npos)
      << r.warnings[1];

  const SessionContents c = ReadSession(dir / "new.mcap");
  EXPECT_TRUE(c.complete);
  EXPECT_EQ(c.info.wire_schema_version, wire::kWireSchemaVersion);
  EXPECT_EQ(c.info.config_text, "episode { iterations: 40 }\n");
  EXPECT_EQ(c.info.domain_id, 80u);
  EXPECT_EQ(c.info.start_unix_ns, 1'600'000'000'000'000'000);
  ASSERT_EQ(c.samples.size(), 6u);
  for (int i = 0; i < 3; ++i) {
    const SessionSample& s = c.samples[static_cast<std::size_t>(i)];
    EXPECT_EQ(c.topics[s.topic].name, "brids/pose");
    EXPECT_EQ(s.receive_unix_ns, 5000 + i);
    EXPECT_EQ(s.source_timestamp_ns, 5000 + i - 7);
    // The old beetle id 100 becomes this schema's (the other ids are kept as they were).
    wire::Pose want{i == 2 ? wire::kInsectEntityId : i + 1,
                    wire::EntityKind::kInsect,
                    100.5 + i,
                    -20.25,
                    0.125 * i,
                    2,
                    static_cast<std::uint32_t>(i),
                    77};
    EXPECT_EQ(std::get<wire::Pose>(s.value), want) << i;
  }
  EXPECT_EQ(std::get<wire::EStop>(c.samples[3].value), (wire::EStop{4, true, "bumper, left", 0}));
  EXPECT_EQ(std::get<wire::QTable>(c.samples[4].value),
            (wire::QTable{2, 0, 2, 2, {0.5, -1.5, 2.25, 3.0}, {1, 2, 3, 4}}));
  const auto& rec = std::get<wire::EpisodeRecord>(c.samples[5].value);
  EXPECT_EQ(rec.seed, 18446744073709551615ULL);
  ASSERT_EQ(rec.scores.size(), 2u);
  EXPECT_EQ(rec.scores[1].agent_id, 2);
  EXPECT_EQ(rec.scores[1].weight, 0.5);
  EXPECT_EQ(rec.absent_reasons, std::vector<std::string>{"agent 3: gone"});
}

TEST(LegacyLog, NotALogIsAnErrorAtOffsetZero) {
  const auto dir = test::TestDir("legacy_not");
  std::ofstream(dir / "x.log") << "episode,arrival\n";
  EXPECT_EQ(test::ErrorOf<LegacyLogError>([&] { ReadLegacyLog(dir / "x.log"); }),
            (dir / "x.log").string() + ": offset 0: not a BRIDS log (no BRIDSLOG magic)");
}

}  // namespace
}  // namespace brids::record
