#include "idl/record/mcap/records.hpp"

#include <zlib.h>

#include <limits>

namespace brids::mcap {

std::uint32_t Crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  // zlib takes uInt lengths: feed large spans in pieces.
  constexpr std::size_t kPiece = std::numeric_limits<uInt>::max();
  while (!bytes.empty()) {
    const std::size_t n = std::min(bytes.size(), kPiece);
    crc = static_cast<std::uint32_t>(::crc32(crc, bytes.data(), static_cast<uInt>(n)));
    bytes = bytes.subspan(n);
  }
  return crc;
}

namespace internal {

const char* OpName(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "MessageIndex";
    case kChunkIndex:
      return "ChunkIndex";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "AttachmentIndex";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "MetadataIndex";
    case kSummaryOffset:
      return "SummaryOffset";
    case kDataEnd:
      return "DataEnd";
    default:
      return "unknown record";
  }
}

void Builder::Str(std::string_view s) {
  U32(static_cast<std::uint32_t>(s.size()));
  bytes.insert(bytes.end(), s.begin(), s.end());
}

void Builder::Map(const KeyValues& m) {
  Builder entries;
  for (const auto& [k, v] : m) {
    entries.Str(k);
    entries.Str(v);
  }
  U32(static_cast<std::uint32_t>(entries.bytes.size()));
  Raw(entries.bytes);
}

Bytes Builder::Record(std::uint8_t op, std::span<const std::uint8_t> content) {
  Builder b;
  b.bytes.reserve(kRecordPrefix + content.size());
  b.U8(op);
  b.U64(content.size());
  b.Raw(content);
  return std::move(b.bytes);
}

void Fail(std::string_view file, std::uint64_t offset, const std::string& what) {
  throw Error(std::string(file) + ": offset " + std::to_string(offset) + ": " + what);
}

void Cursor::Fail(const std::string& what) const {
  internal::Fail(file_, offset(), std::string(record_) + ": " + what);
}

std::span<const std::uint8_t> Cursor::Take(std::uint64_t n, const char* field) {
  if (n > left()) {
    Fail("expected " + std::to_string(n) + " bytes for " + field + ", " + std::to_string(left()) +
         " left");
  }
  auto out = data_.subspan(pos_, static_cast<std::size_t>(n));
  pos_ += static_cast<std::size_t>(n);
  return out;
}

std::uint64_t Cursor::Le(int n, const char* field) {
  const auto b = Take(static_cast<std::uint64_t>(n), field);
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | b[static_cast<std::size_t>(i)];
  return v;
}

std::string Cursor::Str(const char* field) {
  const auto n = U32(field);
  const auto b = Take(n, field);
  return {b.begin(), b.end()};
}

Bytes Cursor::Bytes32(const char* field) {
  const auto n = U32(field);
  const auto b = Take(n, field);
  return {b.begin(), b.end()};
}

KeyValues Cursor::Map(const char* field) {
  const auto n = U32(field);
  const std::uint64_t start = offset();
  Cursor entries(Take(n, field), start, file_, record_);
  KeyValues out;
  while (entries.left() > 0) {
    std::string k = entries.Str(field);
    std::string v = entries.Str(field);
    out[std::move(k)] = std::move(v);
  }
  return out;
}

}  // namespace internal
}  // namespace brids::mcap
