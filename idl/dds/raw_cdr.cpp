#include "idl/dds/raw_cdr.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <limits>
#include <thread>

namespace brids::dds {
namespace {
constexpr std::uint32_t kBatch = 64;
}  // namespace

namespace internal {

// The sertype Cyclone uses in this participant's domain for 'type'. Cyclone interns one sertype
// per type and domain, shared by every topic of that type; the C API has no call that returns
// it, but every sample a reader takes points at it. So: write a zero sample on a private probe
// topic of the same type (never one BRIDS uses) to a local reader and keep the type of what
// it takes. A serdata made with this sertype is written without conversion (the bytes go on
// the wire as given); one of any other sertype would be decoded and re-encoded.
ddsi_sertype* DomainSertype(dds_entity_t participant, const dds_topic_descriptor_t* type) {
  std::string probe = std::string("brids_raw_cdr_probe_") + type->m_typename;
  std::replace(probe.begin(), probe.end(), ':', '_');
  const std::string where = "RawWriter sertype probe (" + probe + ")";
  internal::OwnedHandle topic(
      Check(dds_create_topic(participant, type, probe.c_str(), nullptr, nullptr), where));
  internal::OwnedHandle reader(
      Check(dds_create_reader(participant, topic.handle(), nullptr, nullptr), where));
  internal::OwnedHandle writer(
      Check(dds_create_writer(participant, topic.handle(), nullptr, nullptr), where));
  // A zero sample (empty strings and sequences), allocated as Cyclone allocates samples.
  struct Zero {
    void* p;
    ~Zero() { dds_free(p); }
  } zero{dds_alloc(type->m_size)};
  Check(dds_write(writer.handle(), zero.p), where);
  const Deadline deadline = In(std::chrono::seconds(2));
  while (true) {
    ddsi_serdata* sd = nullptr;
    dds_sample_info_t si;
    const dds_return_t n = Check(dds_takecdr(reader.handle(), &sd, 1, &si, 0), where);
    if (n == 1) {
      ddsi_sertype* st = ddsi_sertype_ref(sd->type);
      ddsi_serdata_unref(sd);
      return st;
    }
    if (Clock::now() > deadline) throw DdsError(where + ": no local sample", DDS_RETCODE_TIMEOUT);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

namespace {
constexpr std::uint32_t kXcdr2 = 2;              // CDR_ENC_VERSION_2
constexpr std::uint8_t kDelimitedCdr2Le = 0x09;  // D_CDR2_LE, the second header byte
constexpr std::uint8_t kDelimitedCdr2Be = 0x08;  // D_CDR2_BE
}  // namespace

std::vector<std::uint8_t> EncodeCdr(const dds_topic_descriptor_t* type, const void* sample) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, kXcdr2);
  struct Fini {
    dds_ostream_t& os;
    ~Fini() { dds_ostream_fini(&os); }
  } fini{os};
  // Native byte order is little endian on every machine BRIDS runs on (static_assert below):
  // the header says D_CDR2_LE, as Cyclone's own serialiser does.
  static_assert(std::endian::native == std::endian::little);
  dds_stream_write(&os, static_cast<const char*>(sample), type->m_ops);
  const std::uint32_t body = os.m_index;
  const std::uint32_t padding = (4 - body % 4) % 4;  // the body is padded to 4 bytes
  std::vector<std::uint8_t> out(4 + body + padding, 0);
  out[1] = kDelimitedCdr2Le;
  out[3] = static_cast<std::uint8_t>(padding);  // encapsulation options: trailing padding
  std::memcpy(out.data() + 4, os.m_buffer, body);
  return out;
}

std::string DecodeCdr(const dds_topic_descriptor_t* type, std::span<const std::uint8_t> cdr,
                      void* sample) {
  if (cdr.size() < 4) return std::to_string(cdr.size()) + " bytes: no encapsulation header";
  if (cdr[0] != 0 || (cdr[1] != kDelimitedCdr2Le && cdr[1] != kDelimitedCdr2Be)) {
    return "encapsulation " + std::to_string(cdr[0]) + "/" + std::to_string(cdr[1]) +
           " is not XCDR2 delimited (0/8 or 0/9)";
  }
  if (cdr.size() - 4 > std::numeric_limits<std::uint32_t>::max() / 2) return "too large";
  if (cdr.size() - 4 < (cdr[3] & 0x03u)) return "the padding is longer than the body";
  const auto size = static_cast<std::uint32_t>(cdr.size() - 4 - (cdr[3] & 0x03u));
  // An aligned, writable copy: normalising swaps bytes in place and checks every length.
  std::vector<std::uint64_t> buffer((size + 7) / 8 + 1, 0);
  char* data = reinterpret_cast<char*>(buffer.data());
  std::memcpy(data, cdr.data() + 4, size);
  std::uint32_t at = 0;
  const bool swap = (cdr[1] == kDelimitedCdr2Be) == (std::endian::native == std::endian::little);
  if (dds_stream_normalize_data(data, &at, size, swap, kXcdr2, type->m_ops) == nullptr) {
    return "the " + std::to_string(size) + "-byte body is not a " + type->m_typename;
  }
  dds_istream_t is;
  dds_istream_init(&is, size, data, kXcdr2);
  dds_stream_read(&is, static_cast<char*>(sample), type->m_ops);
  dds_istream_fini(&is);
  return "";
}

}  // namespace internal

RawReader::RawReader(const Participant& participant, const dds_topic_descriptor_t* type,
                     std::string_view topic, QosProfile profile, const QosOptions& options)
    : name_(topic),
      type_(type),
      participant_(participant.handle()),
      topic_(internal::CreateTopic(participant.handle(), type, topic, profile, options)),
      reader_(Check(dds_create_reader(participant.handle(), topic_.handle(),
                                      MakeQos(profile, options).get(), nullptr),
                    "dds_create_reader(" + name_ + ")")),
      unread_(Check(dds_create_readcondition(reader_.handle(), DDS_NOT_READ_SAMPLE_STATE |
                                                                   DDS_ANY_VIEW_STATE |
                                                                   DDS_ANY_INSTANCE_STATE),
                    "dds_create_readcondition(" + name_ + ")")) {}

std::vector<RawSample> RawReader::Take() {
  std::vector<RawSample> out;
  std::array<ddsi_serdata*, kBatch> data{};
  std::array<dds_sample_info_t, kBatch> infos{};
  while (true) {
    const auto n = static_cast<std::uint32_t>(CheckCall(
        dds_takecdr(reader_.handle(), data.data(), kBatch, infos.data(), 0), "dds_takecdr", name_));
    for (std::uint32_t i = 0; i < n; ++i) {
      RawSample s;
      s.cdr.resize(ddsi_serdata_size(data[i]));
      ddsi_serdata_to_ser(data[i], 0, s.cdr.size(), s.cdr.data());
      ddsi_serdata_unref(data[i]);
      s.info = internal::ConvertInfo(infos[i]);
      out.push_back(std::move(s));
    }
    if (n < kBatch) return out;
  }
}

bool RawReader::WaitForData(Deadline deadline) const {
  return internal::WaitOn(participant_, unread_.handle(), deadline);
}

MatchedStatus RawReader::Matched() const {
  return internal::SubscriptionMatched(reader_.handle(), name_);
}

bool RawReader::WaitForWriters(std::uint32_t count, Deadline deadline) const {
  return internal::PollUntil([&] { return Matched().current >= count; }, deadline,
                             std::chrono::milliseconds(5));
}

RawWriter::RawWriter(const Participant& participant, const dds_topic_descriptor_t* type,
                     std::string_view topic, QosProfile profile, const QosOptions& options)
    : name_(topic),
      topic_(internal::CreateTopic(participant.handle(), type, topic, profile, options)),
      writer_(
          Check(dds_create_writer(participant.handle(), topic_.handle(),
                                  MakeQos(profile, WriterOptions(profile, options)).get(), nullptr),
                "dds_create_writer(" + name_ + ")")),
      sertype_(internal::DomainSertype(participant.handle(), type)) {}

RawWriter::~RawWriter() {
  if (sertype_ != nullptr) ddsi_sertype_unref(sertype_);
}

void RawWriter::Write(std::span<const std::uint8_t> cdr,
                      std::optional<std::int64_t> source_timestamp_ns) {
  ddsrt_iovec_t iov;
  iov.iov_base = const_cast<std::uint8_t*>(cdr.data());  // read only: Cyclone copies it
  iov.iov_len = static_cast<ddsrt_iov_len_t>(cdr.size());
  ddsi_serdata* sd = ddsi_serdata_from_ser_iov(sertype_, SDK_DATA, 1, &iov, cdr.size());
  if (sd == nullptr) {
    throw DdsError("ddsi_serdata_from_ser_iov(" + name_ + "): " + std::to_string(cdr.size()) +
                       " bytes are not a sample of this type",
                   DDS_RETCODE_BAD_PARAMETER);
  }
  if (source_timestamp_ns) {
    sd->timestamp.v = *source_timestamp_ns;
    sd->statusinfo = 0;
    CheckCall(dds_forwardcdr(writer_.handle(), sd), "dds_forwardcdr", name_);  // consumes sd
  } else {
    CheckCall(dds_writecdr(writer_.handle(), sd), "dds_writecdr", name_);  // consumes sd
  }
}

MatchedStatus RawWriter::Matched() const {
  return internal::PublicationMatched(writer_.handle(), name_);
}

bool RawWriter::WaitForReaders(std::uint32_t count, Deadline deadline) const {
  return internal::PollUntil([&] { return Matched().current >= count; }, deadline,
                             std::chrono::milliseconds(5));
}

}  // namespace brids::dds
