#include "idl/record/mcap/mcap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <sstream>

namespace brids::mcap {
namespace {

Bytes ToBytes(const std::string& s) { return {s.begin(), s.end()}; }

// A small file: 2 schemas, 3 channels, 'n' messages spread over several chunks, metadata.
struct Sample {
  Bytes file;
  Contents expected;
};

Sample MakeFile(int n, std::uint64_t chunk_size, bool zstd = false) {
  std::ostringstream os;
  Sample s;
  {
    Writer w(os, {.chunk_size = chunk_size, .profile = "x-test", .library = "test", .zstd = zstd});
    const auto pose = w.AddSchema("demo::Pose", "omgidl", std::string_view("struct Pose {};"));
    const auto frame = w.AddSchema("demo::Frame", "omgidl", std::string_view("struct Frame {};"));
    const auto a = w.AddChannel(pose, "brids/pose", "cdr", {{"qos", "reliable"}});
    const auto b = w.AddChannel(frame, "brids/frame", "cdr");
    const auto c = w.AddChannel(0, "raw", "x-bytes");
    w.AddMetadata("deployment", {{"config", "sim_local"}, {"schema", "5"}});
    const std::uint16_t channels[] = {a, b, c};
    for (int i = 0; i < n; ++i) {
      Message m;
      m.channel_id = channels[i % 3];
      m.sequence = static_cast<std::uint32_t>(i);
      m.log_time_ns = 1000 + static_cast<std::uint64_t>(i) * 10;
      m.publish_time_ns = 990 + static_cast<std::uint64_t>(i) * 10;
      m.data.assign(static_cast<std::size_t>(5 + i % 7), static_cast<std::uint8_t>(0xA0 + i));
      w.Write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data);
      s.expected.messages.push_back(m);
    }
    w.AddMetadata("end", {{"frames", std::to_string(n)}});
    w.Close();
  }
  s.expected.profile = "x-test";
  s.expected.library = "test";
  s.expected.schemas[1] = {1, "demo::Pose", "omgidl", ToBytes("struct Pose {};")};
  s.expected.schemas[2] = {2, "demo::Frame", "omgidl", ToBytes("struct Frame {};")};
  s.expected.channels[1] = {1, 1, "brids/pose", "cdr", {{"qos", "reliable"}}};
  s.expected.channels[2] = {2, 2, "brids/frame", "cdr", {}};
  s.expected.channels[3] = {3, 0, "raw", "x-bytes", {}};
  s.expected.metadata = {{"deployment", {{"config", "sim_local"}, {"schema", "5"}}},
                         {"end", {{"frames", std::to_string(n)}}}};
  const std::string bytes = os.str();
  s.file.assign(bytes.begin(), bytes.end());
  return s;
}

void ExpectSameContents(const Contents& got, const Contents& want) {
  EXPECT_EQ(got.profile, want.profile);
  EXPECT_EQ(got.library, want.library);
  EXPECT_EQ(got.schemas, want.schemas);
  EXPECT_EQ(got.channels, want.channels);
  EXPECT_EQ(got.metadata, want.metadata);
  ASSERT_EQ(got.messages.size(), want.messages.size());
  for (std::size_t i = 0; i < want.messages.size(); ++i) {
    EXPECT_EQ(got.messages[i], want.messages[i]) << "message " << i;
  }
}

// Offset of the first occurrence of 'needle' in 'hay'.
std::size_t Find(const Bytes& hay, const Bytes& needle) {
  const auto it = std::search(hay.begin(), hay.end(), needle.begin(), needle.end());
  EXPECT_NE(it, hay.end());
  return static_cast<std::size_t>(it - hay.begin());
}

TEST(Mcap, RoundTripThroughTheSummaryAndTheScan) {
  const Sample s = MakeFile(40, 200);
  const Contents indexed = ReadIndexed(s.file, "t.mcap");
  ExpectSameContents(indexed, s.expected);
  ASSERT_TRUE(indexed.statistics.has_value());
  EXPECT_EQ(indexed.statistics->message_count, 40U);
  EXPECT_EQ(indexed.statistics->channel_count, 3U);
  EXPECT_EQ(indexed.statistics->schema_count, 2U);
  EXPECT_EQ(indexed.statistics->metadata_count, 2U);
  EXPECT_EQ(indexed.statistics->message_start_time, 1000U);
  EXPECT_EQ(indexed.statistics->message_end_time, 1390U);
  EXPECT_EQ(indexed.statistics->channel_message_counts.at(1), 14U);
  EXPECT_GT(indexed.chunk_count, 3U);  // 200-byte chunks: several
  EXPECT_EQ(indexed.statistics->chunk_count, indexed.chunk_count);

  const Recovered scanned = Recover(s.file, "t.mcap");
  EXPECT_TRUE(scanned.complete) << scanned.problem;
  EXPECT_EQ(scanned.dropped_bytes, 0U);
  EXPECT_EQ(scanned.valid_bytes, s.file.size());
  ExpectSameContents(scanned.contents, s.expected);
}

TEST(Mcap, ZstdChunksRoundTrip) {
  const Sample s = MakeFile(40, 200, true);
  const Sample plain = MakeFile(40, 200, false);
  EXPECT_LT(s.file.size(), plain.file.size());  // repetitive payloads compress
  EXPECT_NE(std::search(s.file.begin(), s.file.end(), std::begin("zstd"), std::end("zstd") - 1),
            s.file.end());
  ExpectSameContents(ReadIndexed(s.file, "z.mcap"), s.expected);
  const Recovered r = Recover(s.file, "z.mcap");
  EXPECT_TRUE(r.complete) << r.problem;
  ExpectSameContents(r.contents, s.expected);
}

TEST(Mcap, TornOrCorruptZstdChunkIsDroppedWhole) {
  const Sample s = MakeFile(30, 150, true);
  std::size_t previous = 0;
  for (std::size_t k = 0; k <= s.file.size(); ++k) {
    const Recovered r = Recover(std::span<const std::uint8_t>(s.file.data(), k), "cut.mcap");
    ASSERT_GE(r.contents.messages.size(), previous);
    for (std::size_t i = 0; i < r.contents.messages.size(); ++i) {
      ASSERT_EQ(r.contents.messages[i], s.expected.messages[i]);
    }
    previous = r.contents.messages.size();
  }
  EXPECT_EQ(previous, 30U);
  std::mt19937 rng(5);
  for (int round = 0; round < 500; ++round) {
    Bytes f = s.file;
    f[std::uniform_int_distribution<std::size_t>(8, f.size() - 9)(rng)] ^= 0x5A;
    try {
      ReadIndexed(f, "z.mcap");
    } catch (const Error&) {
    }
    const Recovered r = Recover(f, "z.mcap");
    for (std::size_t i = 0; i < r.contents.messages.size() && i < 30; ++i) {
      EXPECT_EQ(r.contents.messages[i].sequence, s.expected.messages[i].sequence);
    }
  }
}

TEST(Mcap, EmptyFileIsValid) {
  std::ostringstream os;
  { Writer(os, {}).Close(); }
  const std::string b = os.str();
  const Bytes file(b.begin(), b.end());
  const Contents c = ReadIndexed(file, "empty.mcap");
  EXPECT_TRUE(c.messages.empty());
  EXPECT_EQ(c.library, "brids_mcap");
  EXPECT_TRUE(Recover(file, "empty.mcap").complete);
}

TEST(Mcap, FileWriterWritesTheSameAsTheStreamWriter) {
  const auto path = std::filesystem::path(testing::TempDir()) / "brids_mcap_file_writer.mcap";
  {
    WriterOptions options;
    options.chunk_size = 64;
    Writer w(path, options);
    const auto ch = w.AddChannel(0, "t", "x");
    for (std::uint32_t i = 0; i < 10; ++i) w.Write(ch, i, i, i, Bytes(20, 1));
  }  // the destructor closes
  const Contents c = ReadIndexedFile(path);
  EXPECT_EQ(c.messages.size(), 10U);
  std::filesystem::remove(path);
}

// A file cut at any byte (a writer killed mid-write, a disk full) never crashes either
// reader; the scan returns a prefix of the messages that grows only when a chunk becomes whole.
TEST(Mcap, TornFileAtEveryByteOffsetRecoversAPrefix) {
  const Sample s = MakeFile(30, 150);
  const std::size_t n = s.file.size();
  std::size_t previous = 0;
  std::set<std::size_t> counts;
  for (std::size_t k = 0; k <= n; ++k) {
    const std::span<const std::uint8_t> cut(s.file.data(), k);
    Recovered r;
    ASSERT_NO_THROW(r = Recover(cut, "cut.mcap")) << "cut at " << k;
    EXPECT_EQ(r.valid_bytes + r.dropped_bytes, k);
    const auto& got = r.contents.messages;
    ASSERT_LE(got.size(), s.expected.messages.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i], s.expected.messages[i]) << "cut at " << k << ", message " << i;
    }
    EXPECT_GE(got.size(), previous) << "cut at " << k;
    previous = got.size();
    counts.insert(got.size());
    if (k < n) {
      EXPECT_FALSE(r.complete) << "cut at " << k;
      EXPECT_FALSE(r.problem.empty());
      EXPECT_THROW(ReadIndexed(cut, "cut.mcap"), Error) << "cut at " << k;
    }
  }
  const Contents whole = ReadIndexed(s.file, "whole.mcap");
  EXPECT_EQ(previous, s.expected.messages.size());
  // Chunks are atomic: the count takes one value per whole-chunk prefix, no more.
  EXPECT_EQ(counts.size(), whole.chunk_count + 1);
}

TEST(Mcap, ChunkCrcMismatchIsDetectedAndNamed) {
  Sample s = MakeFile(30, 150);
  // The last message's payload (0xA0 + 29 repeated), inside the last chunk.
  const std::size_t at = Find(s.file, Bytes(5 + 29 % 7, static_cast<std::uint8_t>(0xA0 + 29)));
  s.file[at] ^= 0x01;
  try {
    ReadIndexed(s.file, "bad.mcap");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mcap: offset "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Chunk record at offset"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("CRC mismatch"), std::string::npos) << e.what();
  }
  const Recovered r = Recover(s.file, "bad.mcap");
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.problem.find("CRC mismatch"), std::string::npos) << r.problem;
  EXPECT_LT(r.contents.messages.size(), 30U);
  EXPECT_GT(r.contents.messages.size(), 0U);
  EXPECT_LT(r.valid_bytes, at);
}

TEST(Mcap, SummaryCrcMismatchIsDetectedAndNamed) {
  Sample s = MakeFile(10, 150);
  // The summary's Statistics record (opcode 0x0B, then its length 8+2+4*4+8+8+4+3*10 = 76).
  const Bytes stats_prefix = {0x0B, 76, 0, 0, 0, 0, 0, 0, 0};
  const std::size_t at = Find(s.file, stats_prefix);
  s.file[at + 9] ^= 0x40;  // message_count
  try {
    ReadIndexed(s.file, "bad.mcap");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("summary CRC mismatch"), std::string::npos) << e.what();
  }
  // The data section is intact: the scan reads it whole.
  const Recovered r = Recover(s.file, "bad.mcap");
  EXPECT_EQ(r.contents.messages.size(), 10U);
}

TEST(Mcap, DataSectionCrcMismatchIsDetectedAndNamed) {
  Sample s = MakeFile(10, 150);
  s.file[Find(s.file, ToBytes("sim_local"))] ^= 0x20;  // a metadata value: outside chunks
  for (const bool indexed : {true, false}) {
    std::string what;
    if (indexed) {
      try {
        ReadIndexed(s.file, "bad.mcap");
      } catch (const Error& e) {
        what = e.what();
      }
    } else {
      what = Recover(s.file, "bad.mcap").problem;
    }
    EXPECT_NE(what.find("data section CRC mismatch"), std::string::npos) << what;
  }
}

TEST(Mcap, ImpossibleLengthNamesTheOffsetAndTheRecord) {
  Sample s = MakeFile(10, 150);
  // The first chunk record: opcode 0x06; make its content length absurd.
  std::size_t chunk = 8;  // walk the top-level records from the header on
  while (s.file[chunk] != 0x06) {
    std::uint64_t len = 0;
    for (int i = 8; i >= 1; --i) len = (len << 8) | s.file[chunk + static_cast<std::size_t>(i)];
    chunk += 9 + static_cast<std::size_t>(len);
    ASSERT_LT(chunk, s.file.size());
  }
  s.file[chunk + 6] = 0x7F;
  const Recovered r = Recover(s.file, "bad.mcap");
  EXPECT_EQ(r.valid_bytes, chunk);
  EXPECT_NE(r.problem.find("offset " + std::to_string(chunk)), std::string::npos) << r.problem;
  EXPECT_NE(r.problem.find("Chunk record: content length"), std::string::npos) << r.problem;
  EXPECT_THROW(ReadIndexed(s.file, "bad.mcap"), Error);
}

// Seeded random corruption: both readers either read the file or throw Error, never crash
// (run under the sanitizers by ./brids test).
TEST(Mcap, RandomCorruptionNeverCrashes) {
  const Sample s = MakeFile(20, 120);
  std::mt19937 rng(17);
  std::uniform_int_distribution<std::size_t> where(0, s.file.size() - 1);
  std::uniform_int_distribution<int> value(0, 255);
  for (int round = 0; round < 3000; ++round) {
    Bytes f = s.file;
    for (int i = 0; i < 1 + round % 3; ++i) f[where(rng)] = static_cast<std::uint8_t>(value(rng));
    try {
      ReadIndexed(f, "fuzz.mcap");
    } catch (const Error&) {
    }
    try {
      const Recovered r = Recover(f, "fuzz.mcap");
      EXPECT_EQ(r.valid_bytes + r.dropped_bytes, f.size());
    } catch (const Error&) {  // only for a file that no longer starts with the magic
      EXPECT_FALSE(std::equal(f.begin(), f.begin() + 8, s.file.begin()));
    }
  }
}

TEST(Mcap, NotAnMcapFileIsRefused) {
  EXPECT_THROW(Recover(ToBytes("hello world, not mcap"), "x"), Error);
  EXPECT_THROW(ReadIndexed(ToBytes("hello"), "x"), Error);
}

TEST(Mcap, WriterRefusesUnknownIdsAndWritesAfterClose) {
  std::ostringstream os;
  Writer w(os, {});
  EXPECT_THROW(w.AddChannel(3, "t", "cdr"), Error);
  EXPECT_THROW(w.Write(1, 0, 0, 0, Bytes{}), Error);
  const auto ch = w.AddChannel(0, "t", "cdr");
  w.Write(ch, 0, 0, 0, Bytes{1});
  w.Close();
  EXPECT_THROW(w.Write(ch, 0, 0, 0, Bytes{}), Error);
}

TEST(Mcap, Crc32IsTheStandardOne) {
  // The check value of CRC-32/ISO-HDLC.
  EXPECT_EQ(Crc32(ToBytes("123456789")), 0xCBF43926U);
}

}  // namespace
}  // namespace brids::mcap
