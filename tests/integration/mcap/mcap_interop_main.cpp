// Test equipment for the MCAP interoperability tests (tests/js/mcap_check.mjs drives it):
//   brids_mcap_interop write [--zstd] OUT.mcap OUT.json   Pose, EStop, QTable and EpisodeRecord
//   samples
//       written by typed DDS writers on loopback domain 140, taken as the CDR bytes Cyclone
//       carries (RawReader), recorded with brids_mcap (omgidl schemas from idl/wire/brids.idl);
//       OUT.json lists each message and the values written, for an independent decoder.
//   brids_mcap_interop torn OUT.mcap STALL_AT    writes messages (payload: 24 bytes of its
//       sequence number) through a file sink that stops after STALL_AT bytes, prints
//       "stalled", and waits (at most 60 s) to be killed: a writer killed mid-chunk.
//   brids_mcap_interop dump [--recover] FILE     prints what brids_mcap reads as JSON.
// Exit: 0 ok, 2 bad command line, 1 failure (one line on stderr).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <streambuf>
#include <string>
#include <thread>

#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/raw_cdr.hpp"
#include "idl/record/mcap/mcap.hpp"
#include "tests/integration/mcap/wire_json.hpp"

namespace {

using namespace std::chrono_literals;
namespace test_json = brids::test_json;
using brids::dds::In;

using test_json::Big;
using test_json::Json;
using test_json::Quote;

template <typename T, typename F>
std::string List(const std::vector<T>& v, F f) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + f(v[i]);
  return out + "]";
}

std::string Hex(std::span<const std::uint8_t> b) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  for (const auto x : b) {
    out += kDigits[x >> 4];
    out += kDigits[x & 15];
  }
  return out;
}

namespace wire = brids::wire;

std::uint64_t NowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

// Writes each value with a typed writer, takes it as bytes and records it on its channel.
struct Recording {
  brids::mcap::Writer& mcap;
  std::vector<std::string>& manifest;
  std::uint16_t schema_of(std::string_view type) {
    auto it = schemas.find(std::string(type));
    if (it != schemas.end()) return it->second;
    return schemas[std::string(type)] = mcap.AddSchema(type, "omgidl", brids::dds::WireIdlText());
  }
  std::map<std::string, std::uint16_t> schemas;

  template <typename T>
  void Record(const brids::dds::Participant& p, const brids::dds::TopicDef<T>& topic,
              const std::vector<T>& values) {
    brids::dds::Writer<T> writer(p, topic);
    brids::dds::RawReader reader(p, topic);
    if (!writer.WaitForReaders(1, In(5s)))
      throw std::runtime_error("no match on " + writer.topic_name());
    const std::uint16_t channel =
        mcap.AddChannel(schema_of(brids::dds::WireTypeName<T>()), topic.name, "cdr",
                        {{"qos_profile", std::to_string(static_cast<int>(topic.profile))}});
    std::uint32_t sequence = 0;
    for (const T& v : values) {
      writer.Write(v);
      std::optional<brids::dds::RawSample> got;
      const auto deadline = In(5s);
      while (!got && reader.WaitForData(deadline)) {
        for (auto& s : reader.Take()) {
          if (s.info.valid) got = std::move(s);
        }
      }
      if (!got) throw std::runtime_error("no raw sample on " + writer.topic_name());
      const std::uint64_t log_time = NowNs();
      const auto publish_time = static_cast<std::uint64_t>(got->info.source_timestamp_ns);
      mcap.Write(channel, sequence, log_time, publish_time, got->cdr);
      manifest.push_back(
          "{\"topic\":" + Quote(topic.name) + ",\"type\":" + Quote(brids::dds::WireTypeName<T>()) +
          ",\"sequence\":" + std::to_string(sequence) + ",\"log_time\":" + Big(log_time) +
          ",\"publish_time\":" + Big(publish_time) + ",\"cdr\":" + Quote(Hex(got->cdr)) +
          ",\"value\":" + Json(v) + "}");
      ++sequence;
    }
  }
};

int Write(const std::string& out, const std::string& json, bool zstd) {
  brids::dds::Domain domain(140, brids::dds::CycloneXml(brids::config::Network()));
  brids::dds::Participant participant(domain, "mcap-interop");
  brids::mcap::WriterOptions options;
  options.chunk_size = 512;  // several chunks
  options.zstd = zstd;
  brids::mcap::Writer mcap(std::filesystem::path(out), options);
  std::vector<std::string> manifest;
  Recording rec{mcap, manifest, {}};
  std::vector<wire::Pose> poses;
  for (int i = 0; i < 12; ++i) {
    poses.push_back({1 + i % 3, i % 4 == 3 ? wire::EntityKind::kInsect : wire::EntityKind::kRobot,
                     100.5 + i, -200.25 * i, 0.125 * i, 2, static_cast<std::uint32_t>(i + 1),
                     1700000000000000000LL + i, wire::PoseSource::kTracker, 0.5 + 0.03125 * i});
  }
  rec.Record(participant, brids::dds::kPoseTopic, poses);
  rec.Record(participant, brids::dds::kEStopTopic,
             std::vector<wire::EStop>{{3, true, "bumper \"hit\" \\ wall", 11}, {3, false, "", 12}});
  rec.Record(participant, brids::dds::kQTableTopic,
             std::vector<wire::QTable>{
                 {2, 4, 2, 3, {0.5, -1.25, 3.0, 4.5, -5.75, 6.0}, {1, 0, 2, 0, 3, 9}},
                 {1, 4, 0, 0, {}, {}}});
  rec.Record(participant, brids::dds::kEpisodeRecordTopic,
             std::vector<wire::EpisodeRecord>{{7,
                                               true,
                                               255,
                                               500,
                                               339.375,
                                               {1, 2, 3},
                                               {{1, 0.926, 0.395}, {2, 0.5, 0.25}},
                                               "score_weighted",
                                               18446744073709551615ULL,
                                               {4},
                                               1,
                                               {"agent 4: its process is gone"}}});
  mcap.AddMetadata("brids", {{"wire_schema_version", std::to_string(wire::kWireSchemaVersion)},
                             {"deployment", "interop test"}});
  mcap.Close();
  std::ofstream j(json);
  j << "{\"messages\":[";
  for (std::size_t i = 0; i < manifest.size(); ++i) j << (i ? ",\n" : "\n") << manifest[i];
  j << "]}\n";
  if (!j) throw std::runtime_error(json + ": write failed");
  return 0;
}

// A file sink that stops forever after 'limit' bytes: the process is killed mid-write.
class StallingSink : public std::streambuf {
 public:
  StallingSink(int fd, std::uint64_t limit) : fd_(fd), limit_(limit) {}

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    auto left = static_cast<std::uint64_t>(n);
    const std::uint64_t room = limit_ - written_;
    const std::uint64_t now = std::min(left, room);
    if (now > 0 && ::write(fd_, s, now) != static_cast<ssize_t>(now)) return 0;
    written_ += now;
    if (now < left) {
      std::cout << "stalled " << written_ << std::endl;
      std::this_thread::sleep_for(60s);  // the test kills us long before
      std::cerr << "brids_mcap_interop torn: not killed within 60 s\n";
      std::_Exit(1);
    }
    return n;
  }
  int_type overflow(int_type c) override {
    if (c == traits_type::eof()) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    return xsputn(&ch, 1) == 1 ? c : traits_type::eof();
  }

 private:
  int fd_;
  std::uint64_t limit_;
  std::uint64_t written_ = 0;
};

int Torn(const std::string& out, std::uint64_t stall_at) {
  std::FILE* f = std::fopen(out.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error(out + ": cannot create");
  StallingSink sink(fileno(f), stall_at);
  std::ostream os(&sink);
  brids::mcap::WriterOptions options;
  options.chunk_size = 1024;
  brids::mcap::Writer mcap(os, options, out);
  const auto ch = mcap.AddChannel(0, "torn", "x-sequence");
  for (std::uint32_t i = 0;; ++i) {
    const std::vector<std::uint8_t> payload(24, static_cast<std::uint8_t>(i & 0xFF));
    mcap.Write(ch, i, 1000 + i, 1000 + i, payload);
  }
}

std::string DumpContents(const brids::mcap::Contents& c) {
  std::string out =
      "{\"profile\":" + Quote(c.profile) + ",\"library\":" + Quote(c.library) + ",\"schemas\":[";
  bool first = true;
  for (const auto& [id, s] : c.schemas) {
    out += std::string(first ? "" : ",") + "{\"id\":" + std::to_string(id) +
           ",\"name\":" + Quote(s.name) + ",\"encoding\":" + Quote(s.encoding) +
           ",\"data\":" + Quote(Hex(s.data)) + "}";
    first = false;
  }
  out += "],\"channels\":[";
  first = true;
  const auto kv = [](const brids::mcap::KeyValues& m) {
    std::string o = "{";
    for (const auto& [k, v] : m) o += (o.size() > 1 ? "," : "") + Quote(k) + ":" + Quote(v);
    return o + "}";
  };
  for (const auto& [id, ch] : c.channels) {
    out += std::string(first ? "" : ",") + "{\"id\":" + std::to_string(id) +
           ",\"schema_id\":" + std::to_string(ch.schema_id) + ",\"topic\":" + Quote(ch.topic) +
           ",\"message_encoding\":" + Quote(ch.message_encoding) +
           ",\"metadata\":" + kv(ch.metadata) + "}";
    first = false;
  }
  out += "],\"messages\":" + List(c.messages, [](const brids::mcap::Message& m) {
           return "{\"channel_id\":" + std::to_string(m.channel_id) +
                  ",\"sequence\":" + std::to_string(m.sequence) +
                  ",\"log_time\":" + Big(m.log_time_ns) +
                  ",\"publish_time\":" + Big(m.publish_time_ns) +
                  ",\"data\":" + Quote(Hex(m.data)) + "}";
         });
  out += ",\"metadata\":" + List(c.metadata, [&](const brids::mcap::Metadata& m) {
           return "{\"name\":" + Quote(m.name) + ",\"metadata\":" + kv(m.values) + "}";
         });
  return out + ",\"chunk_count\":" + std::to_string(c.chunk_count);
}

int Dump(const std::string& file, bool recover) {
  if (recover) {
    const auto r = brids::mcap::RecoverFile(file);
    std::cout << DumpContents(r.contents) << ",\"complete\":" << (r.complete ? "true" : "false")
              << ",\"valid_bytes\":" << r.valid_bytes << ",\"dropped_bytes\":" << r.dropped_bytes
              << ",\"problem\":" << Quote(r.problem) << "}\n";
  } else {
    std::cout << DumpContents(brids::mcap::ReadIndexedFile(file)) << "}\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  try {
    if (a.size() == 3 && a[0] == "write") return Write(a[1], a[2], false);
    if (a.size() == 4 && a[0] == "write" && a[1] == "--zstd") return Write(a[2], a[3], true);
    if (a.size() == 3 && a[0] == "torn") return Torn(a[1], std::stoull(a[2]));
    if (a.size() == 2 && a[0] == "dump") return Dump(a[1], false);
    if (a.size() == 3 && a[0] == "dump" && a[1] == "--recover") return Dump(a[2], true);
  } catch (const std::exception& e) {
    std::cerr << "brids_mcap_interop: " << e.what() << "\n";
    return 1;
  }
  std::cerr
      << "usage: brids_mcap_interop write [--zstd] OUT.mcap OUT.json | torn OUT.mcap STALL_AT | "
         "dump [--recover] FILE\n";
  return 2;
}
