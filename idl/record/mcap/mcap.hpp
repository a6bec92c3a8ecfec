// MCAP (https://mcap.dev/spec, major version 0) written and read by BRIDS itself: no C++ MCAP
// library is packaged for Debian 12. Plain C++20, no DDS. See idl/record/mcap/README.md.
//
// Writer: schemas, channels and metadata go straight into the data section; messages are
// batched into chunks (uncompressed, or zstd; CRC-32 of their uncompressed records) of about
// options.chunk_size bytes, each followed by its message indexes and flushed to the file whole, so
// a writer killed mid-run leaves every chunk flushed before the kill readable. Close() writes Data
// End (data-section CRC), the summary (schemas, channels, statistics, chunk indexes, metadata
// indexes), the summary offsets and the footer (summary CRC).
//
// Reader: ReadIndexed() reads a whole file through its summary (footer → summary → chunk
// indexes → chunks), checking every CRC; Recover() scans a file from its start and keeps
// every whole record up to the first torn or corrupt one (a file cut by a kill), saying how
// many bytes it dropped and why. Every length and offset taken from the file is checked
// against the bytes there: a bad file gives an Error naming the file, the byte offset, the
// record and what was expected, never a crash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace brids::mcap {

using Bytes = std::vector<std::uint8_t>;
using KeyValues = std::map<std::string, std::string>;

// A malformed, truncated or corrupt file (reading), or a write that failed or misused the
// API (writing). what(): "<file>: offset <n>: <record>: <what was expected>".
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Schema {
  std::uint16_t id = 0;
  std::string name;      // e.g. "brids::wire::Pose"
  std::string encoding;  // e.g. "omgidl"
  Bytes data;            // e.g. the IDL text
  bool operator==(const Schema&) const = default;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  KeyValues metadata;
  bool operator==(const Channel&) const = default;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  Bytes data;
  bool operator==(const Message&) const = default;
};

struct Metadata {
  std::string name;
  KeyValues values;
  bool operator==(const Metadata&) const = default;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

// What a file holds. Messages are in file order (chunk by chunk).
struct Contents {
  std::string profile;
  std::string library;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<Message> messages;
  std::vector<Metadata> metadata;
  std::optional<Statistics> statistics;  // from the summary (ReadIndexed only)
  std::uint32_t chunk_count = 0;         // chunks read
};

struct WriterOptions {
  std::uint64_t chunk_size = 1024 * 1024;  // a chunk is closed once its records reach this
  std::string profile;                     // Header.profile ("" or e.g. "x-brids")
  std::string library = "brids_mcap";      // Header.library
  bool zstd = false;                       // compress chunks with zstd (else none)
};

class Writer {
 public:
  // Creates (truncates) 'path'; throws Error if it cannot be opened.
  explicit Writer(const std::filesystem::path& path, WriterOptions options = {});
  // Writes to 'out', which must outlive the writer; the name is for error messages.
  explicit Writer(std::ostream& out, WriterOptions options = {}, std::string name = "<stream>");
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  // Close()s if not closed (errors are then swallowed: call Close() to see them).
  ~Writer();

  // Ids count from 1 in call order.
  std::uint16_t AddSchema(std::string_view name, std::string_view encoding,
                          std::span<const std::uint8_t> data);
  std::uint16_t AddSchema(std::string_view name, std::string_view encoding, std::string_view text);
  // 'schema_id' 0 (no schema) or one returned by AddSchema, else Error.
  std::uint16_t AddChannel(std::uint16_t schema_id, std::string_view topic,
                           std::string_view message_encoding, const KeyValues& metadata = {});
  // 'channel_id' must come from AddChannel, else Error.
  void Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, std::span<const std::uint8_t> data);
  void AddMetadata(std::string_view name, const KeyValues& values);
  // Writes the open chunk (if any) and flushes the stream.
  void FlushChunk();
  // Finishes the file (summary, footer, magic). Idempotent; nothing may be added after.
  void Close();

  [[nodiscard]] std::uint64_t bytes_written() const { return position_; }

 private:
  void Start();  // magic and header
  void Emit(std::span<const std::uint8_t> bytes);
  void EmitData(std::span<const std::uint8_t> bytes);  // data section: counts into its CRC
  void CheckOpen(const char* call) const;

  std::unique_ptr<std::ofstream> file_;
  std::ostream* out_;
  std::string name_;
  WriterOptions options_;
  std::uint64_t position_ = 0;
  std::uint32_t data_crc_ = 0;
  bool closed_ = false;

  std::vector<Bytes> schema_records_;   // content of each Schema record, for the summary
  std::vector<Bytes> channel_records_;  // content of each Channel record
  std::vector<Bytes> chunk_index_records_;
  std::vector<Bytes> metadata_index_records_;
  Statistics stats_;
  bool any_message_ = false;

  // The open chunk.
  Bytes chunk_;
  std::uint64_t chunk_start_ = 0;
  std::uint64_t chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
};

// Reads a complete file through its summary, checking the summary, data-section and chunk
// CRCs and the statistics. Throws Error on any defect (a torn file has no footer: Recover).
Contents ReadIndexed(std::span<const std::uint8_t> file, std::string_view name);
Contents ReadIndexedFile(const std::filesystem::path& path);

struct Recovered {
  Contents contents;
  bool complete = false;            // the data section ended with a valid Data End and the file
                                    // with a footer and magic: nothing was lost
  std::uint64_t valid_bytes = 0;    // bytes from the start that were read whole
  std::uint64_t dropped_bytes = 0;  // the rest (0 when complete)
  std::string problem;              // why the scan stopped early ("" when complete)
};

// Scans a file from its start (no summary needed) and keeps every whole, valid record up to
// the first torn or corrupt one: a file whose writer was killed opens up to its last whole
// chunk. Throws Error only if the bytes do not begin like an MCAP file.
Recovered Recover(std::span<const std::uint8_t> file, std::string_view name);
Recovered RecoverFile(const std::filesystem::path& path);

// CRC-32 (ISO-HDLC, as zlib and MCAP).
std::uint32_t Crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace brids::mcap
