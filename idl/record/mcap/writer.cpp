#include <zstd.h>

#include <algorithm>

#include "idl/record/mcap/mcap.hpp"
#include "idl/record/mcap/records.hpp"

namespace brids::mcap {

using internal::Builder;

Writer::Writer(const std::filesystem::path& path, WriterOptions options)
    : file_(std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc)),
      out_(file_.get()),
      name_(path.string()),
      options_(std::move(options)) {
  if (!*file_) throw Error(name_ + ": cannot create the file");
  Start();
}

Writer::Writer(std::ostream& out, WriterOptions options, std::string name)
    : out_(&out), name_(std::move(name)), options_(std::move(options)) {
  Start();
}

void Writer::Start() {
  EmitData(internal::kMagic);
  Builder header;
  header.Str(options_.profile);
  header.Str(options_.library);
  EmitData(Builder::Record(internal::kHeader, header.bytes));
}

Writer::~Writer() {
  try {
    Close();
  } catch (const Error&) {  // NOLINT(bugprone-empty-catch): documented; Close() reports it
  }
}

void Writer::Emit(std::span<const std::uint8_t> bytes) {
  out_->write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  if (!*out_) {
    throw Error(name_ + ": offset " + std::to_string(position_) + ": write failed");
  }
  position_ += bytes.size();
}

void Writer::EmitData(std::span<const std::uint8_t> bytes) {
  Emit(bytes);
  data_crc_ = Crc32(bytes, data_crc_);
}

void Writer::CheckOpen(const char* call) const {
  if (closed_) throw Error(name_ + ": " + call + " after Close()");
}

std::uint16_t Writer::AddSchema(std::string_view name, std::string_view encoding,
                                std::span<const std::uint8_t> data) {
  CheckOpen("AddSchema");
  if (schema_records_.size() >= 0xFFFF) throw Error(name_ + ": more than 65535 schemas");
  const auto id = static_cast<std::uint16_t>(schema_records_.size() + 1);
  Builder b;
  b.U16(id);
  b.Str(name);
  b.Str(encoding);
  b.U32(static_cast<std::uint32_t>(data.size()));
  b.Raw(data);
  EmitData(Builder::Record(internal::kSchema, b.bytes));
  schema_records_.push_back(std::move(b.bytes));
  return id;
}

std::uint16_t Writer::AddSchema(std::string_view name, std::string_view encoding,
                                std::string_view text) {
  return AddSchema(name, encoding,
                   std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::uint16_t Writer::AddChannel(std::uint16_t schema_id, std::string_view topic,
                                 std::string_view message_encoding, const KeyValues& metadata) {
  CheckOpen("AddChannel");
  if (schema_id > schema_records_.size()) {
    throw Error(name_ + ": AddChannel(" + std::string(topic) + "): unknown schema id " +
                std::to_string(schema_id));
  }
  if (channel_records_.size() >= 0xFFFF) throw Error(name_ + ": more than 65535 channels");
  const auto id = static_cast<std::uint16_t>(channel_records_.size() + 1);
  Builder b;
  b.U16(id);
  b.U16(schema_id);
  b.Str(topic);
  b.Str(message_encoding);
  b.Map(metadata);
  EmitData(Builder::Record(internal::kChannel, b.bytes));
  channel_records_.push_back(std::move(b.bytes));
  stats_.channel_message_counts[id] = 0;
  return id;
}

void Writer::Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) {
  CheckOpen("Write");
  if (channel_id == 0 || channel_id > channel_records_.size()) {
    throw Error(name_ + ": Write: unknown channel id " + std::to_string(channel_id));
  }
  if (chunk_.empty()) {
    chunk_start_ = log_time_ns;
    chunk_end_ = log_time_ns;
  }
  chunk_start_ = std::min(chunk_start_, log_time_ns);
  chunk_end_ = std::max(chunk_end_, log_time_ns);
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_.size());
  Builder b;
  b.U8(internal::kMessage);
  b.U64(2 + 4 + 8 + 8 + data.size());
  b.U16(channel_id);
  b.U32(sequence);
  b.U64(log_time_ns);
  b.U64(publish_time_ns);
  b.Raw(data);
  chunk_.insert(chunk_.end(), b.bytes.begin(), b.bytes.end());

  stats_.message_count += 1;
  stats_.channel_message_counts[channel_id] += 1;
  stats_.message_start_time =
      any_message_ ? std::min(stats_.message_start_time, log_time_ns) : log_time_ns;
  stats_.message_end_time =
      any_message_ ? std::max(stats_.message_end_time, log_time_ns) : log_time_ns;
  any_message_ = true;
  if (chunk_.size() >= options_.chunk_size) FlushChunk();
}

void Writer::AddMetadata(std::string_view name, const KeyValues& values) {
  CheckOpen("AddMetadata");
  Builder b;
  b.Str(name);
  b.Map(values);
  const std::uint64_t offset = position_;
  const Bytes record = Builder::Record(internal::kMetadata, b.bytes);
  EmitData(record);
  Builder index;
  index.U64(offset);
  index.U64(record.size());
  index.Str(name);
  metadata_index_records_.push_back(std::move(index.bytes));
  stats_.metadata_count += 1;
}

void Writer::FlushChunk() {
  if (chunk_.empty()) {
    out_->flush();
    return;
  }
  const std::uint64_t chunk_offset = position_;
  const char* compression = options_.zstd ? "zstd" : "";
  Bytes packed;
  if (options_.zstd) {
    packed.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(packed.data(), packed.size(), chunk_.data(), chunk_.size(),
                                        ZSTD_CLEVEL_DEFAULT);
    if (ZSTD_isError(n) != 0) {
      throw Error(name_ + ": zstd: " + ZSTD_getErrorName(n));
    }
    packed.resize(n);
  }
  const Bytes& records = options_.zstd ? packed : chunk_;
  Builder chunk;
  chunk.U64(chunk_start_);
  chunk.U64(chunk_end_);
  chunk.U64(chunk_.size());
  chunk.U32(Crc32(chunk_));
  chunk.Str(compression);
  chunk.U64(records.size());
  chunk.Raw(records);
  const Bytes chunk_record = Builder::Record(internal::kChunk, chunk.bytes);

  // The message indexes after the chunk, by channel id; written with the chunk in one go.
  Bytes out = chunk_record;
  Builder offsets;
  for (const auto& [channel, entries] : chunk_index_) {
    offsets.U16(channel);
    offsets.U64(chunk_offset + out.size());
    Builder index;
    index.U16(channel);
    index.U32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      index.U64(time);
      index.U64(offset);
    }
    const Bytes record = Builder::Record(internal::kMessageIndex, index.bytes);
    out.insert(out.end(), record.begin(), record.end());
  }
  EmitData(out);
  out_->flush();
  if (!*out_) throw Error(name_ + ": offset " + std::to_string(position_) + ": flush failed");

  Builder ci;
  ci.U64(chunk_start_);
  ci.U64(chunk_end_);
  ci.U64(chunk_offset);
  ci.U64(chunk_record.size());
  ci.U32(static_cast<std::uint32_t>(offsets.bytes.size()));
  ci.Raw(offsets.bytes);
  ci.U64(out.size() - chunk_record.size());
  ci.Str(compression);
  ci.U64(records.size());
  ci.U64(chunk_.size());
  chunk_index_records_.push_back(std::move(ci.bytes));
  stats_.chunk_count += 1;
  chunk_.clear();
  chunk_index_.clear();
}

void Writer::Close() {
  if (closed_) return;
  closed_ = true;
  FlushChunk();
  Builder data_end;
  data_end.U32(data_crc_);
  Emit(Builder::Record(internal::kDataEnd, data_end.bytes));

  // Summary: groups by opcode, each remembered for its Summary Offset record.
  const std::uint64_t summary_start = position_;
  std::uint32_t summary_crc = 0;
  Builder offsets;
  auto group = [&](std::uint8_t op, const std::vector<Bytes>& contents) {
    if (contents.empty()) return;
    const std::uint64_t start = position_;
    for (const Bytes& c : contents) {
      const Bytes record = Builder::Record(op, c);
      Emit(record);
      summary_crc = Crc32(record, summary_crc);
    }
    offsets.U8(internal::kSummaryOffset);
    offsets.U64(1 + 8 + 8);
    offsets.U8(op);
    offsets.U64(start);
    offsets.U64(position_ - start);
  };
  group(internal::kSchema, schema_records_);
  group(internal::kChannel, channel_records_);
  stats_.schema_count = static_cast<std::uint16_t>(schema_records_.size());
  stats_.channel_count = static_cast<std::uint32_t>(channel_records_.size());
  Builder st;
  st.U64(stats_.message_count);
  st.U16(stats_.schema_count);
  st.U32(stats_.channel_count);
  st.U32(stats_.attachment_count);
  st.U32(stats_.metadata_count);
  st.U32(stats_.chunk_count);
  st.U64(stats_.message_start_time);
  st.U64(stats_.message_end_time);
  Builder counts;
  for (const auto& [channel, n] : stats_.channel_message_counts) {
    counts.U16(channel);
    counts.U64(n);
  }
  st.U32(static_cast<std::uint32_t>(counts.bytes.size()));
  st.Raw(counts.bytes);
  group(internal::kStatistics, {st.bytes});
  group(internal::kChunkIndex, chunk_index_records_);
  group(internal::kMetadataIndex, metadata_index_records_);

  const std::uint64_t summary_offset_start = position_;
  Emit(offsets.bytes);
  summary_crc = Crc32(offsets.bytes, summary_crc);

  Builder footer;
  footer.U8(internal::kFooter);
  footer.U64(internal::kFooterContent);
  footer.U64(summary_start);
  footer.U64(summary_offset_start);
  summary_crc = Crc32(footer.bytes, summary_crc);
  footer.U32(summary_crc);
  Emit(footer.bytes);
  Emit(internal::kMagic);
  out_->flush();
  if (!*out_) throw Error(name_ + ": flush failed");
  if (file_) {
    file_->close();
    if (!*file_) throw Error(name_ + ": close failed");
  }
}

}  // namespace brids::mcap
