#include <zstd.h>

#include <algorithm>

#include "idl/core/file_bytes.hpp"
#include "idl/record/mcap/mcap.hpp"
#include "idl/record/mcap/records.hpp"

namespace brids::mcap {
namespace {

using internal::Cursor;
using internal::Fail;
using Span = std::span<const std::uint8_t>;

// One record of a record sequence: where it is and its content.
struct Record {
  std::uint8_t op = 0;
  std::uint64_t offset = 0;  // of the opcode, from the start of the file
  Span content;
  [[nodiscard]] std::uint64_t end() const {
    return offset + internal::kRecordPrefix + content.size();
  }
};

// The record at 'at' of 'bytes' (whose first byte is at file offset 'base'); nullopt with
// 'why' set if it does not fit in what is left.
std::optional<Record> RecordAt(Span bytes, std::uint64_t base, std::uint64_t at, std::string& why) {
  const std::uint64_t left = bytes.size() - at;
  if (left < internal::kRecordPrefix) {
    why = "expected a record prefix (9 bytes), " + std::to_string(left) + " left";
    return std::nullopt;
  }
  Record r;
  r.op = bytes[at];
  r.offset = base + at;
  std::uint64_t len = 0;
  for (int i = 7; i >= 0; --i) len = (len << 8) | bytes[at + 1 + static_cast<std::uint64_t>(i)];
  if (len > left - internal::kRecordPrefix) {
    why = std::string(internal::OpName(r.op)) + " record: content length " + std::to_string(len) +
          " exceeds the " + std::to_string(left - internal::kRecordPrefix) + " bytes left";
    return std::nullopt;
  }
  r.content = bytes.subspan(at + internal::kRecordPrefix, len);
  return r;
}

Record NeedRecordAt(Span bytes, std::uint64_t base, std::uint64_t at, std::string_view file) {
  std::string why;
  auto r = RecordAt(bytes, base, at, why);
  if (!r) Fail(file, base + at, why);
  return *r;
}

Cursor Open(const Record& r, std::string_view file) {
  return {r.content, r.offset + internal::kRecordPrefix, file, internal::OpName(r.op)};
}

Schema ParseSchema(const Record& r, std::string_view file) {
  Cursor c = Open(r, file);
  Schema s;
  s.id = c.U16("id");
  s.name = c.Str("name");
  s.encoding = c.Str("encoding");
  s.data = c.Bytes32("data");
  return s;
}

Channel ParseChannel(const Record& r, std::string_view file) {
  Cursor c = Open(r, file);
  Channel ch;
  ch.id = c.U16("id");
  ch.schema_id = c.U16("schema_id");
  ch.topic = c.Str("topic");
  ch.message_encoding = c.Str("message_encoding");
  ch.metadata = c.Map("metadata");
  return ch;
}

Message ParseMessage(const Record& r, std::string_view file) {
  Cursor c = Open(r, file);
  Message m;
  m.channel_id = c.U16("channel_id");
  m.sequence = c.U32("sequence");
  m.log_time_ns = c.U64("log_time");
  m.publish_time_ns = c.U64("publish_time");
  const auto data = c.Take(c.left(), "data");
  m.data.assign(data.begin(), data.end());
  return m;
}

Metadata ParseMetadata(const Record& r, std::string_view file) {
  Cursor c = Open(r, file);
  Metadata m;
  m.name = c.Str("name");
  m.values = c.Map("metadata");
  return m;
}

// Records sharing an id must be identical (spec): keeps the first, refuses a different one.
template <typename R>
void Define(std::map<std::uint16_t, R>& by_id, R r, const char* record, std::uint64_t offset,
            std::string_view file) {
  const auto [it, inserted] = by_id.try_emplace(r.id, r);
  if (!inserted && !(it->second == r)) {
    Fail(file, offset,
         std::string(record) + " record: id " + std::to_string(r.id) + " redefined differently");
  }
}

void AddSchema(Contents& out, Schema s, std::uint64_t offset, std::string_view file) {
  if (s.id == 0) return;  // invalid by the spec: ignored
  Define(out.schemas, std::move(s), "Schema", offset, file);
}

void AddChannel(Contents& out, Channel ch, std::uint64_t offset, std::string_view file) {
  if (ch.schema_id != 0 && out.schemas.count(ch.schema_id) == 0) {
    Fail(file, offset,
         "Channel record (topic " + ch.topic + "): unknown schema id " +
             std::to_string(ch.schema_id));
  }
  Define(out.channels, std::move(ch), "Channel", offset, file);
}

void AddMessage(Contents& out, Message m, std::uint64_t offset, std::string_view file) {
  if (out.channels.count(m.channel_id) == 0) {
    Fail(file, offset, "Message record: unknown channel id " + std::to_string(m.channel_id));
  }
  out.messages.push_back(std::move(m));
}

// Parses a Chunk record and every record in it into 'into' (schemas, channels, messages).
// Throws on any defect, leaving 'into' unchanged.
void ReadChunk(const Record& r, std::string_view file, Contents& into) {
  Cursor c = Open(r, file);
  c.U64("message_start_time");
  c.U64("message_end_time");
  const std::uint64_t uncompressed_size = c.U64("uncompressed_size");
  const std::uint32_t crc = c.U32("uncompressed_crc");
  const std::string compression = c.Str("compression");
  const std::uint64_t records_size = c.U64("records length");
  const std::uint64_t records_offset = c.offset();
  const Span stored = c.Take(records_size, "records");
  const std::string where = "Chunk record at offset " + std::to_string(r.offset);
  Bytes unpacked;
  if (compression == "zstd") {
    // Both sizes come from the file: they must agree, and stay below a bound, before any
    // memory is taken for them.
    constexpr std::uint64_t kMaxChunk = std::uint64_t{1} << 30;
    const unsigned long long frame = ZSTD_getFrameContentSize(stored.data(), stored.size());
    if (uncompressed_size > kMaxChunk) {
      Fail(file, r.offset,
           where + ": uncompressed_size " + std::to_string(uncompressed_size) +
               " exceeds the 1 GiB this reader takes");
    }
    if (frame == ZSTD_CONTENTSIZE_ERROR || frame != uncompressed_size) {
      Fail(file, r.offset,
           where + ": zstd frame does not hold the " + std::to_string(uncompressed_size) +
               " bytes uncompressed_size says");
    }
    unpacked.resize(static_cast<std::size_t>(uncompressed_size));
    const std::size_t n =
        ZSTD_decompress(unpacked.data(), unpacked.size(), stored.data(), stored.size());
    if (ZSTD_isError(n) != 0 || n != uncompressed_size) {
      Fail(file, r.offset,
           where + ": zstd: " + (ZSTD_isError(n) != 0 ? ZSTD_getErrorName(n) : "short frame"));
    }
  } else if (!compression.empty()) {
    Fail(file, r.offset, where + ": unsupported compression '" + compression + "' (none, zstd)");
  } else if (uncompressed_size != records_size) {
    Fail(file, r.offset,
         where + ": uncompressed_size " + std::to_string(uncompressed_size) +
             " differs from the records length " + std::to_string(records_size));
  }
  // Offsets inside a compressed chunk count uncompressed bytes from its records field.
  const Span records = compression.empty() ? stored : Span(unpacked);
  if (crc != 0) {
    const std::uint32_t actual = Crc32(records);
    if (actual != crc) {
      Fail(file, r.offset,
           where + ": CRC mismatch: records have CRC-32 " + std::to_string(actual) +
               ", the chunk says " + std::to_string(crc));
    }
  }
  Contents work;  // all or nothing: 'into' changes only once the whole chunk parsed
  work.schemas = into.schemas;
  work.channels = into.channels;
  std::uint64_t at = 0;
  while (at < records.size()) {
    const Record inner = NeedRecordAt(records, records_offset, at, file);
    switch (inner.op) {
      case internal::kSchema:
        AddSchema(work, ParseSchema(inner, file), inner.offset, file);
        break;
      case internal::kChannel:
        AddChannel(work, ParseChannel(inner, file), inner.offset, file);
        break;
      case internal::kMessage:
        AddMessage(work, ParseMessage(inner, file), inner.offset, file);
        break;
      default:
        Fail(file, inner.offset,
             std::string(internal::OpName(inner.op)) + " record not allowed in a chunk");
    }
    at = inner.end() - records_offset;
  }
  into.schemas = std::move(work.schemas);
  into.channels = std::move(work.channels);
  for (auto& m : work.messages) into.messages.push_back(std::move(m));
  into.chunk_count += 1;
}

void CheckMagicAt(Span file, std::uint64_t at, std::string_view name, const char* which) {
  if (file.size() < at + internal::kMagic.size() ||
      !std::equal(internal::kMagic.begin(), internal::kMagic.end(),
                  file.begin() + static_cast<std::ptrdiff_t>(at))) {
    Fail(name, at, std::string("expected the MCAP magic bytes (") + which + ")");
  }
}

void ReadHeader(const Record& r, std::string_view file, Contents& out) {
  if (r.op != internal::kHeader) {
    Fail(file, r.offset,
         std::string("expected the Header record, found ") + internal::OpName(r.op));
  }
  Cursor c = Open(r, file);
  out.profile = c.Str("profile");
  out.library = c.Str("library");
}

}  // namespace

Contents ReadIndexed(Span file, std::string_view name) {
  constexpr std::uint64_t kFooterRecord = internal::kRecordPrefix + internal::kFooterContent;
  const std::uint64_t magic = internal::kMagic.size();
  CheckMagicAt(file, 0, name, "at the start");
  if (file.size() < 2 * magic + kFooterRecord) {
    Fail(name, file.size(), "file too short for a footer and magic (torn? use Recover)");
  }
  CheckMagicAt(file, file.size() - magic, name, "at the end; a torn file? use Recover");
  const std::uint64_t footer_offset = file.size() - magic - kFooterRecord;
  const Record footer = NeedRecordAt(file, 0, footer_offset, name);
  if (footer.op != internal::kFooter || footer.content.size() != internal::kFooterContent) {
    Fail(name, footer_offset, "expected the Footer record (20 bytes) before the end magic");
  }
  Cursor fc = Open(footer, name);
  const std::uint64_t summary_start = fc.U64("summary_start");
  const std::uint64_t summary_offset_start = fc.U64("summary_offset_start");
  const std::uint32_t summary_crc = fc.U32("summary_crc");

  Contents out;
  const Record header = NeedRecordAt(file, 0, magic, name);
  ReadHeader(header, name, out);

  constexpr std::uint64_t kDataEndRecord = internal::kRecordPrefix + 4;
  if (summary_start == 0)
    Fail(name, footer_offset, "Footer: the file has no summary (use Recover)");
  if (summary_start < header.end() + kDataEndRecord || summary_start > footer_offset) {
    Fail(name, footer_offset,
         "Footer: summary_start " + std::to_string(summary_start) +
             " is outside the file's records");
  }
  if (summary_offset_start != 0 &&
      (summary_offset_start < summary_start || summary_offset_start > footer_offset)) {
    Fail(name, footer_offset,
         "Footer: summary_offset_start " + std::to_string(summary_offset_start) +
             " is outside the summary");
  }
  if (summary_crc != 0) {
    const std::uint32_t actual =
        Crc32(file.subspan(summary_start, footer_offset + kFooterRecord - 4 - summary_start));
    if (actual != summary_crc) {
      Fail(name, footer_offset,
           "Footer: summary CRC mismatch: the summary has CRC-32 " + std::to_string(actual) +
               ", the footer says " + std::to_string(summary_crc));
    }
  }
  const std::uint64_t data_end_offset = summary_start - kDataEndRecord;
  const Record data_end = NeedRecordAt(file, 0, data_end_offset, name);
  if (data_end.op != internal::kDataEnd || data_end.end() != summary_start) {
    Fail(name, data_end_offset, "expected the DataEnd record right before the summary");
  }
  Cursor dc = Open(data_end, name);
  const std::uint32_t data_crc = dc.U32("data_section_crc");

  // The summary records.
  const std::uint64_t summary_end =
      summary_offset_start != 0 ? summary_offset_start : footer_offset;
  const Span summary = file.subspan(0, summary_end);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> chunks;  // offset, length
  std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata;
  for (std::uint64_t at = summary_start; at < summary_end;) {
    const Record r = NeedRecordAt(summary, 0, at, name);
    Cursor c = Open(r, name);
    switch (r.op) {
      case internal::kSchema:
        AddSchema(out, ParseSchema(r, name), r.offset, name);
        break;
      case internal::kChannel:
        AddChannel(out, ParseChannel(r, name), r.offset, name);
        break;
      case internal::kChunkIndex: {
        c.U64("message_start_time");
        c.U64("message_end_time");
        const std::uint64_t offset = c.U64("chunk_start_offset");
        const std::uint64_t length = c.U64("chunk_length");
        if (offset < header.end() || offset > data_end_offset ||
            length > data_end_offset - offset) {
          c.Fail("chunk at offset " + std::to_string(offset) + ", length " +
                 std::to_string(length) + " is outside the data section");
        }
        chunks.emplace_back(offset, length);
        break;
      }
      case internal::kMetadataIndex: {
        const std::uint64_t offset = c.U64("offset");
        const std::uint64_t length = c.U64("length");
        if (offset < header.end() || offset > data_end_offset ||
            length > data_end_offset - offset) {
          c.Fail("metadata at offset " + std::to_string(offset) + " is outside the data section");
        }
        metadata.emplace_back(offset, length);
        break;
      }
      case internal::kStatistics: {
        if (out.statistics) c.Fail("a second Statistics record");
        Statistics s;
        s.message_count = c.U64("message_count");
        s.schema_count = c.U16("schema_count");
        s.channel_count = c.U32("channel_count");
        s.attachment_count = c.U32("attachment_count");
        s.metadata_count = c.U32("metadata_count");
        s.chunk_count = c.U32("chunk_count");
        s.message_start_time = c.U64("message_start_time");
        s.message_end_time = c.U64("message_end_time");
        const std::uint32_t n = c.U32("channel_message_counts");
        Cursor counts(c.Take(n, "channel_message_counts"), c.offset() - n, name, "Statistics");
        while (counts.left() > 0) {
          const std::uint16_t ch = counts.U16("channel_message_counts");
          s.channel_message_counts[ch] = counts.U64("channel_message_counts");
        }
        out.statistics = s;
        break;
      }
      case internal::kAttachmentIndex:
        break;
      case internal::kHeader:
      case internal::kFooter:
      case internal::kMessage:
      case internal::kChunk:
      case internal::kMessageIndex:
      case internal::kAttachment:
      case internal::kMetadata:
      case internal::kDataEnd:
        Fail(name, r.offset,
             std::string(internal::OpName(r.op)) + " record not allowed in the summary");
      default:
        break;  // unknown: ignored, as the spec says
    }
    at = r.end();
  }

  std::sort(chunks.begin(), chunks.end());
  const Span data = file.subspan(0, data_end_offset);
  for (const auto& [offset, length] : chunks) {
    const Record r = NeedRecordAt(data, 0, offset, name);
    if (r.op != internal::kChunk || r.end() - r.offset != length) {
      Fail(name, offset,
           "ChunkIndex points at a " + std::string(internal::OpName(r.op)) + " record of " +
               std::to_string(r.end() - r.offset) + " bytes, expected a Chunk of " +
               std::to_string(length));
    }
    ReadChunk(r, name, out);
  }
  for (const auto& [offset, length] : metadata) {
    const Record r = NeedRecordAt(data, 0, offset, name);
    if (r.op != internal::kMetadata || r.end() - r.offset != length) {
      Fail(name, offset, "MetadataIndex does not point at a Metadata record of its length");
    }
    out.metadata.push_back(ParseMetadata(r, name));
  }
  // Checked after the chunks, so a corrupt chunk is named by its own CRC.
  if (data_crc != 0) {
    const std::uint32_t actual = Crc32(file.subspan(0, data_end_offset));
    if (actual != data_crc) {
      Fail(name, data_end_offset,
           "DataEnd: data section CRC mismatch: the data section has "
           "CRC-32 " +
               std::to_string(actual) + ", DataEnd says " + std::to_string(data_crc));
    }
  }

  if (out.statistics) {
    const Statistics& s = *out.statistics;
    if (s.message_count != out.messages.size() || s.chunk_count != out.chunk_count) {
      Fail(name, summary_start,
           "Statistics: " + std::to_string(s.message_count) + " messages in " +
               std::to_string(s.chunk_count) + " chunks, the chunk indexes hold " +
               std::to_string(out.messages.size()) + " in " + std::to_string(out.chunk_count) +
               " (messages outside chunks are not indexed)");
    }
  }
  return out;
}

Recovered Recover(Span file, std::string_view name) {
  const std::uint64_t magic = internal::kMagic.size();
  const std::size_t head = std::min<std::size_t>(file.size(), magic);
  if (!std::equal(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(head),
                  internal::kMagic.begin())) {
    Fail(name, 0, "expected the MCAP magic bytes: not an MCAP file");
  }
  Recovered out;
  auto stop = [&](std::uint64_t at, std::string why) {
    out.valid_bytes = at;
    out.dropped_bytes = file.size() - at;
    out.problem = std::string(name) + ": offset " + std::to_string(at) + ": " + std::move(why);
    return out;
  };
  if (file.size() < magic) return stop(0, "torn inside the magic bytes");
  std::uint64_t at = magic;
  bool first = true;
  while (true) {
    std::string why;
    const auto r = RecordAt(file, 0, at, why);
    if (!r) return stop(at, "torn: " + why);
    try {
      if (first) {
        ReadHeader(*r, name, out.contents);
        first = false;
      } else {
        switch (r->op) {
          case internal::kHeader:
            Fail(name, r->offset, "a second Header record");
          case internal::kSchema:
            AddSchema(out.contents, ParseSchema(*r, name), r->offset, name);
            break;
          case internal::kChannel:
            AddChannel(out.contents, ParseChannel(*r, name), r->offset, name);
            break;
          case internal::kMessage:
            AddMessage(out.contents, ParseMessage(*r, name), r->offset, name);
            break;
          case internal::kChunk:
            ReadChunk(*r, name, out.contents);
            break;
          case internal::kMetadata:
            out.contents.metadata.push_back(ParseMetadata(*r, name));
            break;
          case internal::kDataEnd: {
            Cursor c = Open(*r, name);
            const std::uint32_t crc = c.U32("data_section_crc");
            if (crc != 0) {
              const std::uint32_t actual = Crc32(file.subspan(0, at));
              if (actual != crc) {
                c.Fail("data section CRC mismatch: the data section has CRC-32 " +
                       std::to_string(actual) + ", DataEnd says " + std::to_string(crc));
              }
            }
            // The data section is whole; the rest (summary, footer) only indexes it.
            const std::uint64_t footer_record = internal::kRecordPrefix + internal::kFooterContent;
            const bool tail_ok = file.size() >= r->end() + footer_record + magic &&
                                 file[file.size() - magic - footer_record] == internal::kFooter &&
                                 std::equal(internal::kMagic.begin(), internal::kMagic.end(),
                                            file.end() - static_cast<std::ptrdiff_t>(magic));
            if (!tail_ok) return stop(r->end(), "data section whole, summary or footer torn");
            out.complete = true;
            out.valid_bytes = file.size();
            return out;
          }
          case internal::kFooter: {  // a file without Data End (older writers)
            if (r->end() + magic != file.size() ||
                !std::equal(internal::kMagic.begin(), internal::kMagic.end(),
                            file.begin() + static_cast<std::ptrdiff_t>(r->end()))) {
              Fail(name, r->offset, "Footer record not followed by the end magic");
            }
            out.complete = true;
            out.valid_bytes = file.size();
            return out;
          }
          default:
            break;  // MessageIndex, Attachment, unknown: nothing to keep
        }
      }
    } catch (const Error& e) {
      out.valid_bytes = at;
      out.dropped_bytes = file.size() - at;
      out.problem = e.what();
      return out;
    }
    at = r->end();
  }
}

namespace {
Bytes Load(const std::filesystem::path& path) {
  const auto bytes = ReadFileBytes(path);
  if (!bytes) throw Error(path.string() + ": cannot read the file");
  return {bytes->begin(), bytes->end()};
}
}  // namespace

Contents ReadIndexedFile(const std::filesystem::path& path) {
  const Bytes b = Load(path);
  return ReadIndexed(b, path.string());
}

Recovered RecoverFile(const std::filesystem::path& path) {
  const Bytes b = Load(path);
  return Recover(b, path.string());
}

}  // namespace brids::mcap
