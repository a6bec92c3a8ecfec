#include "idl/dds/raw_cdr.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <algorithm>
#include <array>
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
