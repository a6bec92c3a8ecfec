// The protobuf session log of earlier BRIDS releases (idl/record/log.proto, "BRIDSLOG" files),
// read only to convert it to an MCAP recording (brids_log_convert). Nothing writes this format
// any more; recorder, replay, export and plots read MCAP (session.hpp). log.proto stays in the
// repository for this converter alone.
//
// Reading keeps the old reader's rules: not a log (bad magic) or an unreadable header is a
// LegacyLogError("FILE: offset 0|8: ..."); a torn or corrupt frame, an undecodable record, a
// topic index the header does not list or a payload not of the topic's type is a warning
// "FILE: offset N: ..." and the frame is skipped (the reader resynchronises on the next frame).
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "deploy/recorder/session.hpp"

namespace brids::record {

class LegacyLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LegacyTopic {
  std::string name;     // "brids/pose"
  std::string payload;  // the LogRecord payload field, "pose"
};

struct LegacySample {
  std::uint32_t topic = 0;  // index into LegacyLog::topics
  std::int64_t receive_unix_ns = 0;
  std::int64_t source_timestamp_ns = 0;
  WireValue value;
  std::uint64_t offset = 0;  // of its frame in the file
};

struct LegacyLog {
  SessionInfo info;  // from the header (wire_schema_version: the recorder's)
  std::uint32_t format_version = 0;
  std::vector<LegacyTopic> topics;
  std::vector<LegacySample> samples;
  std::vector<std::string> warnings;
};

LegacyLog ReadLegacyLog(const std::filesystem::path& file, const WarningSink& warn = {});

struct ConvertResult {
  std::uint64_t messages = 0;
  std::vector<std::string> warnings;  // the old log's and the conversion's
};

// Writes 'log' as an MCAP recording: every sample encoded to the CDR the bus carries
// (dds::EncodeCdr), log time = its receive time, publish time = its source timestamp; the
// "brids" metadata from the header (schema version and fingerprint of this build, whose IDL
// the schemas are) plus "brids.converted_from" (the old file, its format and wire schema
// versions). A topic that is not a BRIDS topic of this build is skipped with a warning.
ConvertResult ConvertLegacyLog(const LegacyLog& log, const std::filesystem::path& source,
                               const std::filesystem::path& out, const WarningSink& warn = {});

}  // namespace brids::record
