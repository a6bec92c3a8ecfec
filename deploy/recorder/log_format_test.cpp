// The session log without DDS: every wire type round-trips exactly, and damage a crash or a
// bad disk leaves (a torn last frame at any offset, a flipped byte) is skipped with a warning
// naming the file and byte offset while everything else loads.
#include "deploy/recorder/log_format.hpp"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "deploy/recorder/log_export.hpp"
#include "idl/core/file_bytes.hpp"

namespace brids::record {
namespace {

namespace fs = std::filesystem;

fs::path TestDir(const std::string& name) {
  const auto dir = fs::path(BRIDS_BINARY_DIR) / "test-out" / "record" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

LogHeader Header() {
  LogHeader h;
  h.set_wire_schema_version(wire::kWireSchemaVersion);
  h.set_start_unix_ns(1'700'000'000'000'000'000);
  h.set_config_file("deploy/config/sim_local.pbtxt");
  h.set_config_text("episode { agents: 3 }\n");
  for (const char* t :
       {"pose", "frame", "action", "estop", "episode", "operator_command", "episode_stats",
        "qtable", "qtable_merged", "episode_record", "telemetry"}) {
    LogTopic* topic = h.add_topics();
    topic->set_name(std::string("brids/") + t);
    topic->set_type(t);
  }
  return h;
}

// One sample of every type, every member set to something distinct (seeded).
std::vector<WireValue> EveryType(std::uint32_t k) {
  std::mt19937 rng(k);
  std::uniform_real_distribution<double> u(-1000, 1000);
  wire::Telemetry t{7, wire::LinkState::kDegraded, u(rng), u(rng), {}, -5, 6, 77};
  t.stop_reason = wire::RobotStopReason::kTrackingDisagrees;
  t.stop_detail = "tracked pose did not follow odometry for 2.0 s";
  t.cycles_ok = 1000 + k;
  t.reply_timeouts = 3;
  t.rejected_replies = 4;
  t.reconnects = 5;
  t.targets_clamped = 6;
  t.tracking_error_mm = u(rng);
  wire::EpisodeStats stats{2, 3, 500, u(rng), 0.5, u(rng), u(rng), u(rng), u(rng), u(rng)};
  stats.unobserved_frames = 40 + k;
  stats.remark = "no fresh pose of robot 2 for 40 frames";
  for (std::size_t i = 0; i < t.proximity.size(); ++i)
    t.proximity[i] = static_cast<std::uint16_t>(i * 11 + k);
  return {wire::Pose{static_cast<std::int32_t>(k % 4 + 1), wire::EntityKind::kInsect, u(rng),
                     u(rng), u(rng), 2, k, 123456789, wire::PoseSource::kTracker, 0.75},
          wire::Frame{2, k, 99, 4, true, false, 17, u(rng)},
          wire::Action{3, 2, k, 5, u(rng), u(rng), {true, false, true, false, true}, 42},
          wire::EStop{9, true, "operator, key 'e'", 5},
          wire::EpisodeControl{4, wire::EpisodePhase::kAbort, 0xffffffffffffull, "wss", 6, {1, 3}},
          wire::OperatorCommand{wire::OperatorCommandKind::kClearEstop, 8, 7},
          stats,
          wire::QTable{
              1, 3, 2, 3, {u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)}, {1, 2, 3, 4, 5, 6}},
          wire::MergedQTable{
              2, 3, "score_weighted", {1, 2, 3}, {0.2, 0.3, 0.5}, 1, 2, {u(rng), u(rng)}},
          wire::EpisodeRecord{3,
                              true,
                              255,
                              500,
                              u(rng),
                              {1, 2, 3},
                              {{1, 0.9, 0.4}, {2, 0.5, 0.6}},
                              "score_weighted",
                              1234,
                              {3},
                              2,
                              {"agent 3: no statistics within the collection deadline"}},
          t};
}

// A log of 'n' rounds of every type; returns the samples written.
std::vector<LoggedSample> WriteLog(const fs::path& file, std::uint32_t n) {
  LogWriter w(file, Header());
  std::vector<LoggedSample> written;
  for (std::uint32_t k = 0; k < n; ++k) {
    const auto values = EveryType(k);
    for (std::size_t i = 0; i < values.size(); ++i) {
      LoggedSample s{static_cast<std::uint32_t>(i), 1000 + k, 10 * k, 20 * k, values[i], 0};
      w.Write(s);
      written.push_back(s);
    }
  }
  w.Flush();
  return written;
}

void ExpectSame(const LoggedSample& got, const LoggedSample& want) {
  EXPECT_EQ(got.topic, want.topic);
  EXPECT_EQ(got.receive_unix_ns, want.receive_unix_ns);
  EXPECT_EQ(got.elapsed_ns, want.elapsed_ns);
  EXPECT_EQ(got.source_timestamp_ns, want.source_timestamp_ns);
  EXPECT_TRUE(got.value == want.value) << "payload " << PayloadName(want.value);
}

std::string Bytes(const fs::path& f) { return ReadFileBytes(f).value_or(""); }
void Put(const fs::path& f, const std::string& bytes) {
  std::ofstream(f, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(SessionLog, EveryWireTypeRoundTripsExactly) {
  const auto file = TestDir("roundtrip") / "session.log";
  const auto written = WriteLog(file, 3);
  const LogContents c = ReadLog(file);
  EXPECT_TRUE(c.warnings.empty());
  EXPECT_EQ(c.header.wire_schema_version(), wire::kWireSchemaVersion);
  EXPECT_EQ(c.header.config_text(), "episode { agents: 3 }\n");
  EXPECT_EQ(c.header.start_unix_ns(), 1'700'000'000'000'000'000);
  ASSERT_EQ(c.samples.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) ExpectSame(c.samples[i], written[i]);
}

// log.proto mirrors the IDL: every member of every type is a field of the same name, numbered
// member index + 1, and nothing else (the conversion goes by name; the numbers keep old logs
// readable). Fails when a member is appended to the IDL but not to log.proto.
template <typename T>
void ExpectMirrors(const google::protobuf::Descriptor& d) {
  const auto& members = wire::Describe<T>::kMembers;
  EXPECT_EQ(static_cast<std::size_t>(d.field_count()), members.size())
      << d.name() << " vs " << wire::Describe<T>::kName;
  for (std::size_t i = 0; i < members.size(); ++i) {
    const auto* f = d.FindFieldByName(std::string(members[i]));
    ASSERT_NE(f, nullptr) << d.name() << " has no field " << members[i];
    EXPECT_EQ(f->number(), static_cast<int>(i + 1)) << d.name() << "." << members[i];
  }
}

TEST(SessionLog, LogProtoMirrorsTheIdl) {
  const auto& record = *LogRecord::descriptor();
  std::size_t checked = 0;
  const auto check = [&](const auto& value) {
    using T = std::decay_t<decltype(value)>;
    const auto* f = record.FindFieldByName(std::string(PayloadNameOf<T>()));
    ASSERT_NE(f, nullptr) << PayloadNameOf<T>();
    ExpectMirrors<T>(*f->message_type());
    ++checked;
  };
  for (const WireValue& v : EveryType(0)) std::visit(check, v);
  EXPECT_EQ(checked, std::variant_size_v<WireValue>);
  ExpectMirrors<wire::Actuators>(*Actuators::descriptor());
  ExpectMirrors<wire::AgentScore>(*AgentScore::descriptor());
}

TEST(SessionLog, TornLastFrameIsSkippedAtEveryCut) {
  const auto dir = TestDir("torn");
  const auto file = dir / "session.log";
  const auto written = WriteLog(file, 4);
  const std::string bytes = Bytes(file);
  const std::uint64_t last = ReadLog(file).samples.back().offset;
  // Cuts inside the last frame's header, at its payload's first byte, inside and one short of
  // its end: the last sample is lost with one warning at its offset, the rest loads.
  for (std::uint64_t cut : {last + 1, last + 11, last + kFrameHeaderBytes,
                            last + kFrameHeaderBytes + 5, bytes.size() - 1}) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    const auto torn = dir / "torn.log";
    Put(torn, bytes.substr(0, cut));
    const LogContents c = ReadLog(torn);
    ASSERT_EQ(c.samples.size(), written.size() - 1);
    for (std::size_t i = 0; i < c.samples.size(); ++i) ExpectSame(c.samples[i], written[i]);
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_EQ(c.warnings[0].find(torn.string() + ": offset " + std::to_string(last) + ": "), 0u)
        << c.warnings[0];
    EXPECT_NE(c.warnings[0].find("torn write"), std::string::npos) << c.warnings[0];
  }
  // A cut exactly at a frame boundary loses nothing that was complete, and warns of nothing.
  Put(dir / "clean.log", bytes.substr(0, last));
  const LogContents clean = ReadLog(dir / "clean.log");
  EXPECT_EQ(clean.samples.size(), written.size() - 1);
  EXPECT_TRUE(clean.warnings.empty());
}

TEST(SessionLog, FlippedByteSkipsOnlyThatFrame) {
  const auto dir = TestDir("flip");
  const auto file = dir / "session.log";
  const auto written = WriteLog(file, 4);
  const std::string bytes = Bytes(file);
  const LogContents all = ReadLog(file);
  // In the last frame's payload, in the middle frame's payload, in a middle frame's length.
  for (const auto& [victim, within] : std::vector<std::pair<std::size_t, std::uint64_t>>{
           {all.samples.size() - 1, 20}, {all.samples.size() / 2, 15}, {7, 5}}) {
    const std::uint64_t at = all.samples[victim].offset;
    SCOPED_TRACE("sample " + std::to_string(victim) + " at " + std::to_string(at));
    std::string damaged = bytes;
    damaged[at + within] = static_cast<char>(damaged[at + within] ^ 0x40);
    const auto bad = dir / "bad.log";
    Put(bad, damaged);
    const LogContents c = ReadLog(bad);
    ASSERT_EQ(c.samples.size(), written.size() - 1);
    for (std::size_t i = 0, j = 0; i < written.size(); ++i) {
      if (i == victim) continue;
      ExpectSame(c.samples[j++], written[i]);
    }
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_EQ(c.warnings[0].find(bad.string() + ": offset " + std::to_string(at) + ": "), 0u)
        << c.warnings[0];
  }
}

TEST(SessionLog, NotALogOrBadHeaderIsAnErrorAtOffsetZeroOrEight) {
  const auto dir = TestDir("notalog");
  Put(dir / "text.log", "episode,arrival\n1,255\n");
  try {
    ReadLog(dir / "text.log");
    FAIL() << "no error";
  } catch (const LogError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "text.log").string() + ": offset 0: not a BRIDS log (no BRIDSLOG magic)");
  }
  WriteLog(dir / "session.log", 1);
  Put(dir / "short.log", Bytes(dir / "session.log").substr(0, 14));
  EXPECT_THROW(
      {
        try {
          ReadLog(dir / "short.log");
        } catch (const LogError& e) {
          EXPECT_NE(std::string(e.what()).find(": offset 8: unreadable header"), std::string::npos)
              << e.what();
          throw;
        }
      },
      LogError);
  EXPECT_THROW(ReadLog(dir / "missing.log"), LogError);
}

TEST(SessionLog, RecordOfAnUnknownTopicOrWrongTypeIsSkippedWithAWarning) {
  const auto file = TestDir("topics") / "session.log";
  {
    LogWriter w(file, Header());
    w.Write({0, 1, 1, 1, wire::Pose{}, 0});
    w.Write({42, 2, 2, 2, wire::Pose{}, 0});  // no topic 42 in the header
    w.Write({1, 3, 3, 3, wire::Pose{}, 0});   // brids/frame carrying a pose
    w.Write({1, 4, 4, 4, wire::Frame{}, 0});
  }
  const LogContents c = ReadLog(file);
  ASSERT_EQ(c.samples.size(), 2u);
  EXPECT_EQ(c.samples[0].receive_unix_ns, 1);
  EXPECT_EQ(c.samples[1].receive_unix_ns, 4);
  ASSERT_EQ(c.warnings.size(), 2u);
  EXPECT_NE(c.warnings[0].find("topic index 42 is not in the header"), std::string::npos);
  EXPECT_NE(c.warnings[1].find("topic brids/frame carries pose"), std::string::npos);
}

TEST(SessionLog, TopicSelectionNamesTheUnknownTopic) {
  EXPECT_EQ(CheckTopicSelection({"brids/pose"}, {"brids/pose", "brids/frame"}), "");
  EXPECT_EQ(CheckTopicSelection({"brids/pose", "brids/posse"}, {"brids/pose", "brids/frame"}),
            "unknown topic 'brids/posse' (known: brids/pose, brids/frame)");
}

TEST(SessionLogExport, PoseCsvHoldsTheRecordedValuesExactly) {
  const auto dir = TestDir("export");
  const auto written = WriteLog(dir / "session.log", 3);
  const auto files = ExportCsv(ReadLog(dir / "session.log"), dir / "session.log", dir / "csv");
  EXPECT_EQ(files.size(), 12u);  // 11 topics and config.pbtxt
  std::ifstream in(dir / "csv" / "pose.csv");
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') rows.push_back(line);
  }
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0],
            "receive_unix_ns,elapsed_ns,entity_id,kind,x_mm,y_mm,theta_rad,episode,frame,stamp_ns,"
            "source,quality");
  for (std::uint32_t k = 0; k < 3; ++k) {
    const auto& p = std::get<wire::Pose>(written[k * 11].value);
    double x = 0, y = 0, th = 0;
    int id = 0;
    ASSERT_EQ(std::sscanf(rows[k + 1].c_str(), "%*d,%*d,%d,%*d,%lf,%lf,%lf", &id, &x, &y, &th), 4);
    EXPECT_EQ(id, p.entity_id);
    EXPECT_EQ(x, p.x_mm);  // 17 digits: exact
    EXPECT_EQ(y, p.y_mm);
    EXPECT_EQ(th, p.theta_rad);
  }
  // A table is a row per state and action.
  std::ifstream q(dir / "csv" / "qtable.csv");
  std::size_t qrows = 0;
  while (std::getline(q, line)) qrows += (!line.empty() && line[0] != '#') ? 1 : 0;
  EXPECT_EQ(qrows, 1 + 3 * 6u);
}

}  // namespace
}  // namespace brids::record
