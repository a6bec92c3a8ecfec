// A BRIDS recording: an MCAP file (idl/record/mcap) with one channel per topic, each message
// the sample's CDR bytes as Cyclone DDS carried them, each channel's schema the IDL text of its
// type. The recorder writes it (SessionWriter); replay, export, the plots and the tests read
// it (ReadSession), which also decodes every message into its value type with Cyclone's own
// CDR code (idl/dds/raw_cdr.hpp): nothing here names a member of a message.
//
// In the file (deploy/recorder/README.md has the whole layout):
//   Header      profile "x-brids", library "brids_recorder"
//   Schema      per type: name "brids::wire::Pose", encoding "omgidl", data idl/wire/brids.idl
//   Channel     per topic: "brids/pose", message encoding "cdr", metadata {qos_profile: pose}
//   Metadata    "brids": wire_schema_version, wire_schema_fingerprint, config_file,
//               config_text (the effective deployment config, protobuf text), domain_id,
//               node_name, start_unix_ns
//   Message     log time = receive time (Unix ns), publish time = the source timestamp,
//               sequence = per channel count from 0, data = encapsulation header + XCDR2 body
// Chunks are zstd-compressed, indexed and CRC-checked, closed at 1 MiB or at every Flush().
//
// Reading is strict where the file is not a recording and forgiving where a kill leaves a
// mark: not an MCAP file, or one without the "brids" metadata: SessionError("FILE: ...");
// a file without its summary (the recorder was killed) or with a damaged chunk: a warning
// naming the file and byte offset, and every message up to the last whole chunk loads; a
// message that does not decode as its channel's type, or a channel that is not a BRIDS topic
// of this build: a warning and it is skipped.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "idl/dds/messages.hpp"
#include "idl/dds/topics.hpp"
#include "idl/record/mcap/mcap.hpp"

namespace brids::record {

class SessionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using WireValue = wire::TopicValue;

inline constexpr std::string_view kSessionProfile = "x-brids";
inline constexpr std::string_view kSessionMetadata = "brids";

// What the "brids" metadata record holds.
struct SessionInfo {
  std::uint32_t wire_schema_version = 0;
  std::string wire_schema_fingerprint;
  std::string config_file;  // "<defaults>" when none was given
  std::string config_text;  // the effective config, protobuf text format
  std::uint32_t domain_id = 0;
  std::string node_name;
  std::int64_t start_unix_ns = 0;
};

struct SessionTopic {
  std::string name;     // "brids/pose"
  std::string type;     // the schema name, "brids::wire::Pose"
  std::string profile;  // the QoS profile name, "pose"
};

struct SessionSample {
  std::uint32_t topic = 0;  // index into SessionContents::topics
  std::int64_t receive_unix_ns = 0;
  std::int64_t source_timestamp_ns = 0;
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> cdr;  // as Cyclone carried it
  WireValue value;                // decoded from cdr
};

// Writes a recording (truncating an existing file). Errors: SessionError naming the file.
class SessionWriter {
 public:
  SessionWriter(const std::filesystem::path& file, const SessionInfo& info);
  // A channel for 'topic' (its type's schema added once); returns its topic index (0, 1, ...).
  template <typename T>
  std::uint32_t AddTopic(const dds::TopicDef<T>& topic) {
    return AddTopic(topic.name, wire::Describe<T>::kName, dds::ProfileName(topic.profile));
  }
  std::uint32_t AddTopic(std::string_view name, std::string_view type, std::string_view profile);
  // A further metadata record (the "brids" one is written by the constructor).
  void AddMetadata(std::string_view name, const mcap::KeyValues& values);
  void Write(std::uint32_t topic, std::int64_t receive_unix_ns, std::int64_t source_timestamp_ns,
             std::span<const std::uint8_t> cdr);
  // Writes the open chunk and flushes: a kill afterwards loses nothing written so far.
  void Flush();
  // Writes the summary and footer. Idempotent; the destructor closes too (errors swallowed).
  void Close();
  [[nodiscard]] std::uint64_t messages() const { return messages_; }
  [[nodiscard]] std::uint64_t bytes() const { return mcap_->bytes_written(); }
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  template <typename F>
  auto Guard(F&& f);
  std::filesystem::path file_;
  std::unique_ptr<mcap::Writer> mcap_;
  std::map<std::string, std::uint16_t, std::less<>> schemas_;
  std::vector<std::uint16_t> channels_;  // by topic index
  std::vector<std::uint32_t> sequence_;  // next sequence number by topic index
  std::uint64_t messages_ = 0;
};

using WarningSink = std::function<void(const std::string&)>;

struct SessionContents {
  SessionInfo info;
  std::vector<SessionTopic> topics;    // in channel order
  std::vector<SessionSample> samples;  // in file order
  std::vector<std::string> warnings;   // also given to ReadSession's 'warn'
  bool complete = false;               // the file has its summary and nothing was skipped
};

// Reads and decodes a whole recording (see the top of this file for what is an error and what
// a warning).
SessionContents ReadSession(const std::filesystem::path& file, const WarningSink& warn = {});
// The same from bytes in memory; 'name' stands for the file in errors and warnings.
SessionContents ReadSession(std::span<const std::uint8_t> bytes, std::string_view name,
                            const WarningSink& warn = {});

// The "brids" metadata of 'info' and back (SessionError naming 'source' when a key is missing
// or malformed).
mcap::KeyValues InfoMetadata(const SessionInfo& info);
SessionInfo InfoFromMetadata(const mcap::KeyValues& values, std::string_view source);

// The index of topic 'name', or nullopt.
std::optional<std::uint32_t> TopicIndex(const SessionContents& session, std::string_view name);
std::vector<std::string> TopicNames(const SessionContents& session);

// A --topics selection: "" when every selected name is one of 'known', else the one-line error
// "unknown topic 'x' (known: a, b, ...)". Selected(): 'name' is in it (empty = every topic).
std::string CheckTopicSelection(const std::vector<std::string>& selected,
                                const std::vector<std::string>& known);
bool Selected(const std::vector<std::string>& selected, std::string_view name);

// Wire schema 8 moved the beetle from entity 100 to wire::kInsectEntityId (0) on brids/pose and
// brids/truth (robot ids 1..N no longer stop at 99); recordings and old logs of earlier
// schemas carry it as entity 100, which was never a robot's there (a deployment of 100 robots
// could not run). Replay refuses such a recording's pose topics (it would publish the beetle
// where no node looks for it); the converter of old logs rewrites the id; export and the plots
// tell the beetle by its kind, so they read both.
inline constexpr std::uint32_t kInsectMovedInSchema = 8;
inline constexpr std::int32_t kInsectEntityIdBeforeSchema8 = 100;
// brids/pose or brids/truth: the topics that carry the beetle's entity id.
bool CarriesInsectPoses(std::string_view topic);

}  // namespace brids::record
