// Internal to brids_mcap: the record opcodes, the little-endian builder the writer uses and
// the bounds-checked cursor the reader uses.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "idl/record/mcap/mcap.hpp"

namespace brids::mcap::internal {

inline constexpr std::array<std::uint8_t, 8> kMagic{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::uint64_t kRecordPrefix = 1 + 8;  // opcode + content length
inline constexpr std::uint64_t kFooterContent = 8 + 8 + 4;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

const char* OpName(std::uint8_t op);

// Appends little-endian fields.
class Builder {
 public:
  Bytes bytes;
  void U8(std::uint8_t v) { bytes.push_back(v); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void Raw(std::span<const std::uint8_t> b) { bytes.insert(bytes.end(), b.begin(), b.end()); }
  void Str(std::string_view s);  // uint32 length + bytes
  void Map(const KeyValues& m);  // uint32 byte length + (string, string)...
  // A whole record: opcode, content length, content.
  static Bytes Record(std::uint8_t op, std::span<const std::uint8_t> content);

 private:
  void Le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
};

// Reads little-endian fields of one record's content; every read is bounds-checked and a
// short read throws Error("<file>: offset <o>: <record>: expected N bytes for <field>, M left").
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> data, std::uint64_t file_offset, std::string_view file,
         std::string_view record)
      : data_(data), base_(file_offset), file_(file), record_(record) {}
  std::uint8_t U8(const char* field) { return static_cast<std::uint8_t>(Le(1, field)); }
  std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Le(2, field)); }
  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Le(4, field)); }
  std::uint64_t U64(const char* field) { return Le(8, field); }
  std::span<const std::uint8_t> Take(std::uint64_t n, const char* field);
  std::string Str(const char* field);
  Bytes Bytes32(const char* field);  // uint32 length-prefixed
  KeyValues Map(const char* field);
  [[nodiscard]] std::uint64_t left() const { return data_.size() - pos_; }
  [[nodiscard]] std::uint64_t offset() const { return base_ + pos_; }
  [[noreturn]] void Fail(const std::string& what) const;

 private:
  std::uint64_t Le(int n, const char* field);
  std::span<const std::uint8_t> data_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
  std::string_view file_;
  std::string_view record_;
};

// "<file>: offset <o>: <what>"
[[noreturn]] void Fail(std::string_view file, std::uint64_t offset, const std::string& what);

}  // namespace brids::mcap::internal
