// Raw CDR readers and writers over loopback, in one process on domains 138 and 139 (reserved
// for these tests): a typed write taken as bytes, republished into another domain unchanged.
#include "idl/dds/raw_cdr.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <gtest/gtest.h>

#include <cstring>

#include "idl/core/file_bytes.hpp"
#include "idl/dds/cyclone_xml.hpp"

namespace brids::dds {
namespace {

using namespace std::chrono_literals;

// One loopback domain and its participant.
struct Side {
  explicit Side(std::uint32_t id) : domain(id, CycloneXml(config::Network())), p(domain, "raw") {}
  Domain domain;
  Participant p;
};

// Takes raw samples until one with data arrives (deadline 5 s).
RawSample TakeOne(RawReader& reader) {
  const Deadline deadline = In(5s);
  while (reader.WaitForData(deadline)) {
    for (auto& s : reader.Take()) {
      if (s.info.valid) return s;
    }
  }
  ADD_FAILURE() << "no raw sample on " << reader.topic_name();
  return {};
}

double LeDouble(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint64_t bits = 0;
  for (int i = 7; i >= 0; --i) bits = (bits << 8) | b.at(at + static_cast<std::size_t>(i));
  double d = 0;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

template <typename T>
void RoundTrip(const TopicDef<T>& topic, const T& value, std::uint32_t domain_a,
               std::uint32_t domain_b) {
  Side a(domain_a);
  Side b(domain_b);
  Writer<T> typed_writer(a.p, topic);
  RawReader raw_reader(a.p, topic);
  RawWriter raw_writer(b.p, topic);
  Reader<T> typed_reader(b.p, topic);
  RawReader raw_reader_b(b.p, topic);
  ASSERT_TRUE(typed_writer.WaitForReaders(1, In(5s)));
  ASSERT_TRUE(raw_writer.WaitForReaders(2, In(5s)));

  typed_writer.Write(value);
  const RawSample taken = TakeOne(raw_reader);
  ASSERT_GE(taken.cdr.size(), 8U);
  // XCDR2 little endian for an appendable type (delimited: a DHEADER after the 4-byte
  // encapsulation header, whose value is the body's length).
  EXPECT_EQ(taken.cdr[0], 0x00);
  EXPECT_EQ(taken.cdr[1], 0x09);
  const std::uint32_t dheader = taken.cdr[4] | (taken.cdr[5] << 8) | (taken.cdr[6] << 16) |
                                (static_cast<std::uint32_t>(taken.cdr[7]) << 24);
  const std::size_t padding = taken.cdr[3] & 0x03;  // encapsulation options: trailing padding
  EXPECT_EQ(dheader + 8 + padding, taken.cdr.size());
  EXPECT_GT(taken.info.source_timestamp_ns, 0);
  // Offline, without a domain: the same bytes from the value, the same value from the bytes.
  EXPECT_EQ(EncodeCdr(value), taken.cdr);
  std::string why;
  const std::optional<T> decoded = DecodeCdr<T>(taken.cdr, why);
  ASSERT_TRUE(decoded.has_value()) << why;
  EXPECT_EQ(*decoded, value);

  const std::int64_t stamp = taken.info.source_timestamp_ns - 12345;
  raw_writer.Write(taken.cdr, stamp);
  const auto got = typed_reader.WaitFor([](const T&) { return true; }, In(5s));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(*got, value);
  const RawSample again = TakeOne(raw_reader_b);
  EXPECT_EQ(again.cdr, taken.cdr);  // bit for bit
  EXPECT_EQ(again.info.source_timestamp_ns, stamp);
}

TEST(RawCdr, TypedPoseTakenAsBytesRepublishedIntoAnotherDomainIsEqual) {
  const wire::Pose pose{7,         wire::EntityKind::kInsect,  12.5, -3.25, 1.5, 4, 99,
                        123456789, wire::PoseSource::kTracker, 0.75};
  RoundTrip(kPoseTopic, pose, 138, 139);
}

TEST(RawCdr, StringsAndSequencesSurviveTheRoundTrip) {
  RoundTrip(kEStopTopic, wire::EStop{9, true, "operator pressed the red button", 77}, 138, 139);
  wire::QTable table{3, 5, 2, 3, {1.5, -2.0, 0.25, 4.0, 5.5, -6.0}, {1, 2, 3, 4, 5, 6}};
  RoundTrip(kQTableTopic, table, 139, 138);
  // A sequence of structs and a sequence of strings (each behind its own DHEADER in XCDR2).
  RoundTrip(kEpisodeRecordTopic,
            wire::EpisodeRecord{4,
                                true,
                                12,
                                40,
                                251.5,
                                {1, 2},
                                {{1, 0.75, 0.6}, {2, 0.5, 0.4}},
                                "score_weighted",
                                18446744073709551615ULL,
                                {3},
                                2,
                                {"agent 3: gone", "x"}},
            138, 139);
}

TEST(RawCdr, DecodeRefusesBytesThatAreNoSampleOfTheType) {
  std::string why;
  const std::vector<std::uint8_t> good = EncodeCdr(wire::EStop{9, true, "stop", 77});
  ASSERT_TRUE(DecodeCdr<wire::EStop>(good, why).has_value()) << why;
  // Every cut of the bytes is refused with a reason (the string's length then overruns).
  for (std::size_t n = 0; n + 4 < good.size(); ++n) {
    const std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(n));
    EXPECT_FALSE(DecodeCdr<wire::EStop>(cut, why).has_value()) << n;
    EXPECT_FALSE(why.empty()) << n;
  }
  std::vector<std::uint8_t> plain = good;
  plain[1] = 0x01;  // classic CDR little endian: not what the type is written in
  EXPECT_FALSE(DecodeCdr<wire::EStop>(plain, why).has_value());
  EXPECT_NE(why.find("not XCDR2"), std::string::npos) << why;
  std::vector<std::uint8_t> huge = good;
  huge[4] = 0xFF;  // the DHEADER claims more bytes than there are
  huge[5] = 0xFF;
  EXPECT_FALSE(DecodeCdr<wire::EStop>(huge, why).has_value());
  EXPECT_NE(why.find("is not a brids::wire::EStop"), std::string::npos) << why;
}

TEST(RawCdr, TheBytesAreXcdr2AsTheIdlSays) {
  // Pose per XCDR2 (alignment at most 4): DHEADER, entity_id, kind, then x_mm at body
  // offset 12 (file offset 16): decoded here by hand, not by Cyclone.
  Side a(138);
  Writer<wire::Pose> writer(a.p, kPoseTopic);
  RawReader reader(a.p, kPoseTopic);
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write(
      {42, wire::EntityKind::kRobot, 1500.25, -7.5, 0.5, 1, 2, 3, wire::PoseSource::kSim, 1.0});
  const RawSample s = TakeOne(reader);
  ASSERT_GE(s.cdr.size(), 32U);
  EXPECT_EQ(s.cdr[8], 42);
  EXPECT_EQ(LeDouble(s.cdr, 16), 1500.25);
  EXPECT_EQ(LeDouble(s.cdr, 24), -7.5);
}

// No re-encoding: the type object RawWriter builds samples with is the one of the topic's own
// samples in that domain (Cyclone converts a sample of any other type object through a decode).
TEST(RawCdr, RawWriterUsesTheTopicsOwnTypeObject) {
  Side a(138);
  Writer<wire::Pose> writer(a.p, kPoseTopic);
  Reader<wire::Pose> typed(a.p, kPoseTopic);
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write({});
  ASSERT_TRUE(typed.WaitForData(In(5s)));
  ddsi_serdata* sd = nullptr;
  dds_sample_info_t si;
  ASSERT_EQ(dds_takecdr(typed.handle(), &sd, 1, &si, 0), 1);
  ddsi_sertype* probe = internal::DomainSertype(a.p.handle(), WireTraits<wire::Pose>::Descriptor());
  EXPECT_EQ(probe, sd->type);
  ddsi_sertype_unref(probe);
  ddsi_serdata_unref(sd);
}

TEST(RawCdr, BytesThatAreNoSampleAreRefused) {
  Side b(139);
  RawWriter writer(b.p, kPoseTopic);
  const std::vector<std::uint8_t> junk{0x00, 0x09, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0x7F};
  EXPECT_THROW(writer.Write(junk), DdsError);
}

TEST(RawCdr, SchemaIsTheWireIdlAndTheQualifiedTypeName) {
  EXPECT_EQ(WireTypeName<wire::Pose>(), "brids::wire::Pose");
  EXPECT_EQ(WireTypeName<wire::EpisodeRecord>(), "brids::wire::EpisodeRecord");
  const auto idl = ReadFileBytes(std::filesystem::path(BRIDS_SOURCE_DIR) / "idl/wire/brids.idl");
  ASSERT_TRUE(idl.has_value());
  EXPECT_EQ(WireIdlText(), *idl);
}

}  // namespace
}  // namespace brids::dds
