// The BRIDS session log (idl/record/log.proto): writing, reading and the conversion between
// the wire value types (idl/dds/messages.hpp, plain C++) and their protobuf mirrors. No DDS:
// the recorder and replay nodes (DDS) and the export and plotting tools (no DDS) share it.
//
// Reading is forgiving where a crash can leave a mark and strict where the file is not a log:
//  - not a BRIDS log (bad magic) or an unreadable header: LogError("FILE: offset 0: ...");
//  - a frame the file ends inside (the writer was killed mid-write), a CRC mismatch, an
//    undecodable payload, a record naming a topic the header does not list or whose payload
//    is not that topic's type: a warning "FILE: offset N: ..." and the frame is skipped; after
//    a damaged frame the reader resynchronises on the next frame that checks out, so
//    everything before (and after) the damage loads.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "idl/dds/messages.hpp"
#include "idl/record/durable_file.hpp"
#include "idl/record/log.pb.h"

namespace brids::record {

class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Every message type of the wire contract, in the order of LogRecord's payload fields.
using WireValue =
    std::variant<wire::Pose, wire::Frame, wire::Action, wire::EStop, wire::EpisodeControl,
                 wire::OperatorCommand, wire::EpisodeStats, wire::QTable, wire::MergedQTable,
                 wire::EpisodeRecord, wire::Telemetry>;

// The LogRecord payload field name of a value's type: "pose", "frame", ..., "telemetry".
std::string_view PayloadName(const WireValue& value);
template <typename T>
std::string_view PayloadNameOf() {
  return PayloadName(WireValue(std::in_place_type<T>));
}

// Fills 'record''s payload from 'value'; the inverse returns nullopt for a record without one.
void SetPayload(const WireValue& value, LogRecord& record);
std::optional<WireValue> GetPayload(const LogRecord& record);

// One recorded sample.
struct LoggedSample {
  std::uint32_t topic = 0;  // index into LogHeader.topics
  std::int64_t receive_unix_ns = 0;
  std::int64_t elapsed_ns = 0;
  std::int64_t source_timestamp_ns = 0;
  WireValue value;
  std::uint64_t offset = 0;  // byte offset of its frame in the file (when read)
};

inline constexpr char kFileMagic[8] = {'B', 'R', 'I', 'D', 'S', 'L', 'O', 'G'};
inline constexpr std::uint32_t kLogFormatVersion = 1;
// Frames: FrameBytes, CheckFrame, ResyncFrame (idl/record/durable_file.hpp).

// Appends frames to a new file (truncating an existing one). Throws LogError naming the file.
class LogWriter {
 public:
  LogWriter(const std::filesystem::path& file, const LogHeader& header);
  void Write(const LoggedSample& sample);
  // Pushes buffered frames to the operating system (a kill then loses nothing written).
  void Flush();
  [[nodiscard]] std::uint64_t records() const { return records_; }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  void Put(const std::string& bytes);
  std::filesystem::path file_;
  std::ofstream out_;
  std::uint64_t records_ = 0;
  std::uint64_t bytes_ = 0;
};

using WarningSink = std::function<void(const std::string&)>;

// Reads a log frame by frame. The constructor reads the magic and the header.
class LogReader {
 public:
  // 'warn' receives one line per skipped frame ("FILE: offset N: why; skipped M bytes").
  LogReader(const std::filesystem::path& file, WarningSink warn);
  [[nodiscard]] const LogHeader& header() const { return header_; }
  // The next good sample; nullopt at the end of the file.
  std::optional<LoggedSample> Next();
  [[nodiscard]] std::size_t warnings() const { return warnings_; }
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  void Warn(std::uint64_t at, const std::string& why, std::uint64_t skipped);

  std::filesystem::path file_;
  std::string data_;  // the whole file
  WarningSink warn_;
  LogHeader header_;
  std::uint64_t at_ = 0;
  std::size_t warnings_ = 0;
};

// The whole log: header, every good sample, and the warnings (also given to 'warn').
struct LogContents {
  LogHeader header;
  std::vector<LoggedSample> samples;
  std::vector<std::string> warnings;
};
LogContents ReadLog(const std::filesystem::path& file, const WarningSink& warn = {});

// A --topics selection: "" when every selected name is one of 'known', else the one-line error
// "unknown topic 'x' (known: a, b, ...)". Selected(): 'name' is in it (empty = every topic).
std::string CheckTopicSelection(const std::vector<std::string>& selected,
                                const std::vector<std::string>& known);
bool Selected(const std::vector<std::string>& selected, std::string_view name);
// The names of the header's topics.
std::vector<std::string> TopicNames(const LogHeader& header);

// The index of topic 'name' in 'header', or nullopt.
std::optional<std::uint32_t> TopicIndex(const LogHeader& header, std::string_view name);

}  // namespace brids::record
