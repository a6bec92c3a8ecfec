// Recordings without a DDS domain: every wire type round-trips exactly through the MCAP file
// (bytes, value, times), a file cut at any offset opens up to its last whole chunk, what is
// not a recording is a one-line error, a message that is not its channel's type is skipped
// with a warning, and the CSV columns are the IDL members.
#include "deploy/recorder/session.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "deploy/recorder/csv_export.hpp"
#include "deploy/recorder/session_test_values.hpp"
#include "deploy/recorder/topic_set.hpp"
#include "idl/core/file_bytes.hpp"
#include "idl/dds/raw_cdr.hpp"

namespace brids::record {
namespace {

namespace fs = std::filesystem;

SessionInfo Info() {
  SessionInfo i;
  i.wire_schema_version = wire::kWireSchemaVersion;
  i.wire_schema_fingerprint = std::string(wire::kWireSchemaFingerprint);
  i.config_file = "deploy/config/sim_local.pbtxt";
  i.config_text = "episode { agents: 3 }\n";
  i.domain_id = 42;
  i.node_name = "recorder";
  i.start_unix_ns = 1'700'000'000'000'000'000;
  return i;
}

struct Written {
  std::string topic;
  std::int64_t receive, source;
  std::uint32_t sequence;
  WireValue value;
};

// 'rounds' rounds of one sample of every type on the first topic of that type, the chunk
// flushed after each round; returns what was written in order.
std::vector<Written> WriteSession(const fs::path& file, std::uint32_t rounds) {
  SessionWriter w(file, Info());
  std::map<std::size_t, std::pair<std::uint32_t, std::string>> topic_of_type;  // variant index
  ForEachTopic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    const std::uint32_t index = w.AddTopic(topic);
    topic_of_type.try_emplace(WireValue(std::in_place_type<T>).index(), index,
                              std::string(topic.name));
  });
  std::vector<Written> out;
  std::map<std::uint32_t, std::uint32_t> sequence;
  for (std::uint32_t k = 0; k < rounds; ++k) {
    for (const WireValue& v : test::EveryType(k)) {
      const auto& [index, name] = topic_of_type.at(v.index());
      const std::int64_t t = 1000 + 10 * static_cast<std::int64_t>(out.size());
      std::visit([&](const auto& x) { w.Write(index, t, t - 5, dds::EncodeCdr(x)); }, v);
      out.push_back({name, t, t - 5, sequence[index]++, v});
    }
    w.Flush();
  }
  w.Close();
  return out;
}

void ExpectPrefix(const SessionContents& c, const std::vector<Written>& written) {
  ASSERT_LE(c.samples.size(), written.size());
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const SessionSample& s = c.samples[i];
    EXPECT_EQ(c.topics.at(s.topic).name, written[i].topic) << i;
    EXPECT_EQ(s.receive_unix_ns, written[i].receive) << i;
    EXPECT_EQ(s.source_timestamp_ns, written[i].source) << i;
    EXPECT_EQ(s.sequence, written[i].sequence) << i;
    EXPECT_TRUE(s.value == written[i].value) << i;
    std::visit([&](const auto& x) { EXPECT_EQ(s.cdr, dds::EncodeCdr(x)) << i; }, written[i].value);
  }
}

std::string Bytes(const fs::path& f) { return ReadFileBytes(f).value_or(""); }
void Put(const fs::path& f, std::string_view bytes) {
  std::ofstream(f, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(Session, EveryWireTypeRoundTripsExactly) {
  const auto file = test::TestDir("session_roundtrip") / "session.mcap";
  const auto written = WriteSession(file, 3);
  const SessionContents c = ReadSession(file);
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
  EXPECT_TRUE(c.complete);
  EXPECT_EQ(c.info.wire_schema_version, wire::kWireSchemaVersion);
  EXPECT_EQ(c.info.wire_schema_fingerprint, wire::kWireSchemaFingerprint);
  EXPECT_EQ(c.info.config_text, "episode { agents: 3 }\n");
  EXPECT_EQ(c.info.config_file, "deploy/config/sim_local.pbtxt");
  EXPECT_EQ(c.info.domain_id, 42u);
  EXPECT_EQ(c.info.start_unix_ns, 1'700'000'000'000'000'000);
  ASSERT_EQ(c.topics.size(), dds::kAllTopicNames.size());
  EXPECT_EQ(c.topics[0].name, "brids/pose");
  EXPECT_EQ(c.topics[0].type, "brids::wire::Pose");
  EXPECT_EQ(c.topics[0].profile, "pose");
  ASSERT_EQ(c.samples.size(), written.size());
  ExpectPrefix(c, written);
}

// The file as the MCAP library sees it: chunked zstd, one schema per type (the IDL text),
// metadata "brids".
TEST(Session, TheFileIsChunkedZstdWithOmgidlSchemasAndCdrChannels) {
  const auto file = test::TestDir("session_layout") / "session.mcap";
  WriteSession(file, 3);
  const mcap::Contents c = mcap::ReadIndexedFile(file);
  EXPECT_EQ(c.profile, "x-brids");
  EXPECT_EQ(c.chunk_count, 3u);  // one per Flush
  EXPECT_EQ(c.schemas.size(), std::variant_size_v<WireValue>);
  for (const auto& [id, s] : c.schemas) {
    EXPECT_EQ(s.encoding, "omgidl");
    EXPECT_EQ(std::string(s.data.begin(), s.data.end()), dds::WireIdlText());
  }
  for (const auto& [id, ch] : c.channels) EXPECT_EQ(ch.message_encoding, "cdr") << ch.topic;
  ASSERT_EQ(c.metadata.size(), 1u);
  EXPECT_EQ(c.metadata[0].name, "brids");
  EXPECT_EQ(c.metadata[0].values.at("wire_schema_version"),
            std::to_string(wire::kWireSchemaVersion));
  const auto bytes = Bytes(file);
  EXPECT_NE(bytes.find("zstd"), std::string::npos);
}

// A recorder killed at any moment: every cut of the file opens with a warning naming it, and
// holds a prefix of what was written that contains every whole chunk.
TEST(Session, ACutFileOpensUpToItsLastWholeChunk) {
  const auto dir = test::TestDir("session_cut");
  const auto written = WriteSession(dir / "session.mcap", 4);
  const std::string bytes = Bytes(dir / "session.mcap");
  const auto chunks = mcap::ReadIndexedFile(dir / "session.mcap");
  std::size_t max_seen = 0;
  const std::size_t per_round = test::EveryType(0).size();
  // Until the leading records (header, metadata, schemas, channels) are whole the file is not
  // a recording yet; from the first cut that opens on, every cut opens.
  bool opened = false;
  const std::span<const std::uint8_t> all(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                          bytes.size());
  for (std::size_t cut = 8; cut < bytes.size(); cut += 53) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    SessionContents c;
    try {
      c = ReadSession(all.first(cut), "cut.mcap");
      opened = true;
    } catch (const SessionError& e) {
      ASSERT_FALSE(opened) << e.what();
      EXPECT_EQ(std::string(e.what()).find("cut.mcap: "), 0u) << e.what();
      continue;
    }
    EXPECT_FALSE(c.complete);
    ASSERT_FALSE(c.warnings.empty());
    EXPECT_EQ(c.warnings[0].find("cut.mcap: offset "), 0u) << c.warnings[0];
    EXPECT_EQ(c.samples.size() % per_round, 0u) << "whole chunks only";
    ExpectPrefix(c, written);
    EXPECT_GE(c.samples.size(), max_seen) << "a longer file never holds less";
    max_seen = c.samples.size();
  }
  EXPECT_TRUE(opened);
  EXPECT_EQ(max_seen, written.size());  // the summary alone was lost
  EXPECT_EQ(chunks.chunk_count, 4u);
}

TEST(Session, NotARecordingIsAnErrorNamingTheFile) {
  const auto dir = test::TestDir("session_not");
  Put(dir / "text.mcap", "episode,arrival\n1,255\n");
  EXPECT_EQ(test::ErrorOf<SessionError>([&] { ReadSession(dir / "text.mcap"); }),
            (dir / "text.mcap").string() + ": offset 0: not an MCAP recording (no MCAP magic)");
  {
    mcap::Writer other(dir / "other.mcap");
    other.AddChannel(0, "x", "json");
  }
  EXPECT_EQ(test::ErrorOf<SessionError>([&] { ReadSession(dir / "other.mcap"); }),
            (dir / "other.mcap").string() + ": no 'brids' metadata: not a BRIDS recording");
  EXPECT_THROW(ReadSession(dir / "missing.mcap"), SessionError);
}

TEST(Session, AMessageNotOfItsChannelsTypeOrAForeignChannelIsSkippedWithAWarning) {
  const auto file = test::TestDir("session_foreign") / "s.mcap";
  {
    SessionWriter w(file, Info());
    const auto pose = w.AddTopic(dds::kPoseTopic);
    const auto frame = w.AddTopic(dds::kFrameTopic);
    const auto odd = w.AddTopic("brids/pose_v0", "brids::wire::Pose", "pose");     // not a topic
    const auto wrong = w.AddTopic("brids/action", "brids::wire::Pose", "action");  // wrong type
    w.Write(pose, 1, 1, dds::EncodeCdr(wire::Pose{}));
    // A DHEADER that claims more bytes than follow (an appendable type may be shorter than
    // this build's, so another type's bytes could still decode).
    w.Write(pose, 2, 2, std::vector<std::uint8_t>{0x00, 0x09, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0x7F});
    w.Write(odd, 3, 3, dds::EncodeCdr(wire::Pose{}));
    w.Write(wrong, 4, 4, dds::EncodeCdr(wire::Pose{}));
    w.Write(frame, 5, 5, dds::EncodeCdr(wire::Frame{}));
  }
  const SessionContents c = ReadSession(file);
  ASSERT_EQ(c.samples.size(), 2u);
  EXPECT_EQ(c.samples[0].receive_unix_ns, 1);
  EXPECT_EQ(c.samples[1].receive_unix_ns, 5);
  ASSERT_EQ(c.warnings.size(), 3u);
  EXPECT_NE(c.warnings[0].find("(brids/pose_v0, cdr, schema 'brids::wire::Pose') is not a BRIDS"),
            std::string::npos)
      << c.warnings[0];
  EXPECT_NE(c.warnings[1].find("(it carries brids::wire::Action)"), std::string::npos)
      << c.warnings[1];
  EXPECT_NE(c.warnings[2].find(file.string() + ": brids/pose message 1: "), std::string::npos)
      << c.warnings[2];
  EXPECT_FALSE(c.complete);
}

TEST(Session, TopicSelectionNamesTheUnknownTopic) {
  EXPECT_EQ(CheckTopicSelection({"brids/pose"}, {"brids/pose", "brids/frame"}), "");
  EXPECT_EQ(CheckTopicSelection({"brids/pose", "brids/posse"}, {"brids/pose", "brids/frame"}),
            "unknown topic 'brids/posse' (known: brids/pose, brids/frame)");
}

std::vector<std::string> DataLines(const fs::path& f) {
  std::ifstream in(f);
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') rows.push_back(line);
  }
  return rows;
}

TEST(SessionExport, ColumnsAreTheIdlMembersAndValuesAreExact) {
  const auto dir = test::TestDir("session_export");
  const auto written = WriteSession(dir / "session.mcap", 3);
  const auto files =
      ExportCsv(ReadSession(dir / "session.mcap"), dir / "session.mcap", dir / "csv");
  EXPECT_EQ(files.size(), std::variant_size_v<WireValue> + 1);  // a CSV per type + config
  const auto rows = DataLines(dir / "csv" / "pose.csv");
  ASSERT_EQ(rows.size(), 4u);
  // The IDL's members of Pose, in IDL order (idl/wire/brids.idl), after the two times.
  EXPECT_EQ(rows[0],
            "receive_unix_ns,source_timestamp_ns,entity_id,kind,x_mm,y_mm,theta_rad,episode,frame,"
            "stamp_ns,source,quality");
  for (std::uint32_t k = 0; k < 3; ++k) {
    const auto& want = written[k * test::EveryType(0).size()];
    const auto& p = std::get<wire::Pose>(want.value);
    long long receive = 0, source = 0;
    double x = 0, y = 0, th = 0;
    int id = 0;
    ASSERT_EQ(std::sscanf(rows[k + 1].c_str(), "%lld,%lld,%d,%*d,%lf,%lf,%lf", &receive, &source,
                          &id, &x, &y, &th),
              6);
    EXPECT_EQ(receive, want.receive);
    EXPECT_EQ(source, want.source);
    EXPECT_EQ(id, p.entity_id);
    EXPECT_EQ(x, p.x_mm);  // 17 digits: exact
    EXPECT_EQ(y, p.y_mm);
    EXPECT_EQ(th, p.theta_rad);
  }
  // A sequence of structs is a row per element; a nested struct's members are name.member;
  // a sequence of scalars one column joined by ';'; a fixed array a column per element.
  const auto records = DataLines(dir / "csv" / "episode_record.csv");
  ASSERT_EQ(records.size(), 1u + 3 * 2);
  EXPECT_NE(records[0].find(",live_agent_ids,scores.agent_id,scores.score,scores.weight,strategy,"),
            std::string::npos)
      << records[0];
  EXPECT_NE(records[1].find(",1;2;3,1,0.90000000000000002,0.40000000000000002,score_weighted,"),
            std::string::npos)
      << records[1];
  EXPECT_NE(records[2].find(",1;2;3,2,0.5,0.59999999999999998,score_weighted,"), std::string::npos)
      << records[2];
  const auto actions = DataLines(dir / "csv" / "action.csv");
  EXPECT_NE(actions[0].find(",actuators.odor_pump_1,actuators.odor_pump_2,"), std::string::npos)
      << actions[0];
  const auto telemetry = DataLines(dir / "csv" / "telemetry.csv");
  EXPECT_NE(telemetry[0].find(",proximity_0,proximity_1,"), std::string::npos) << telemetry[0];
  const auto estop = DataLines(dir / "csv" / "estop.csv");
  EXPECT_NE(estop[1].find(",\"operator, key 'e'\","), std::string::npos) << estop[1];
}

}  // namespace
}  // namespace brids::record
