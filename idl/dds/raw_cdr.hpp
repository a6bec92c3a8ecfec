// Samples as their serialized CDR bytes, exactly as Cyclone DDS carries them: the recorder
// records them and replay republishes them bit for bit, without decoding (issue 17).
//
// RawReader takes samples of a topic as bytes: the 4-byte encapsulation header
// (XCDR2 little-endian, appendable: 00 09 ..) followed by the body, plus the SampleInfo (source
// timestamp, instance state). RawWriter publishes given bytes unchanged on a topic, with the
// source timestamp given (or now). The type and QoS of the topic come from the TopicDef as for
// Reader<T> / Writer<T>, so a raw and a typed endpoint of one topic match each other.
//
// Offline: EncodeCdr / DecodeCdr turn a value into those bytes and back with Cyclone's own
// CDR stream code and the type's generated descriptor (no domain, no participant), so tools
// that read a recording (export, plots) and the log converter use exactly the encoding the
// bus uses; raw_cdr_test checks EncodeCdr(v) equals what a typed writer put on the bus.
//
// Schemas: WireIdlText() is idl/wire/brids.idl as built (wire::kWireIdl, generated with the
// types), and WireTypeName<T>() the fully qualified IDL name of T ("brids::wire::Pose"): an
// MCAP schema (encoding "omgidl") is exactly this pair.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "idl/dds/entities.hpp"

struct ddsi_sertype;

namespace brids::dds {

// The text of idl/wire/brids.idl the wire types were generated from.
inline std::string_view WireIdlText() { return wire::kWireIdl; }

// The fully qualified IDL name of a wire type, e.g. "brids::wire::Pose".
template <WireType T>
std::string_view WireTypeName() {
  return wire::Describe<T>::kName;
}

struct RawSample {
  std::vector<std::uint8_t> cdr;  // encapsulation header + body (key fields only if !valid)
  SampleInfo info;
};

namespace internal {
// The bytes (encapsulation header + XCDR2 body) of the C sample 'sample' of 'type'.
std::vector<std::uint8_t> EncodeCdr(const dds_topic_descriptor_t* type, const void* sample);
// Decodes 'cdr' into the zeroed C sample 'sample' of 'type' (the caller frees its contents with
// dds_sample_free(sample, type, DDS_FREE_CONTENTS) either way). "" on success, else why not:
// a short or unknown encapsulation header, or a body that is not a sample of the type.
std::string DecodeCdr(const dds_topic_descriptor_t* type, std::span<const std::uint8_t> cdr,
                      void* sample);
}  // namespace internal

// The bytes Cyclone puts on the bus for 'value' (XCDR2 little endian, as RawSample::cdr).
template <WireType T>
std::vector<std::uint8_t> EncodeCdr(const T& value) {
  typename WireTraits<T>::CType c{};
  WireTraits<T>::ToC(value, c);  // borrows value's buffers: c is not freed
  return internal::EncodeCdr(WireTraits<T>::Descriptor(), &c);
}

// The value 'cdr' holds, or nullopt with 'why' set when the bytes are not a sample of T.
template <WireType T>
std::optional<T> DecodeCdr(std::span<const std::uint8_t> cdr, std::string& why) {
  const dds_topic_descriptor_t* type = WireTraits<T>::Descriptor();
  struct Owned {
    const dds_topic_descriptor_t* type;
    typename WireTraits<T>::CType c{};
    ~Owned() { dds_sample_free(&c, type, DDS_FREE_CONTENTS); }
  } owned{type};
  why = internal::DecodeCdr(type, cdr, &owned.c);
  if (!why.empty()) return std::nullopt;
  return WireTraits<T>::FromC(owned.c);
}

class RawReader {
 public:
  template <WireType T>
  RawReader(const Participant& participant, const TopicDef<T>& topic,
            const QosOptions& options = {})
      : RawReader(participant, WireTraits<T>::Descriptor(), topic.name, topic.profile, options) {}
  RawReader(const Participant& participant, const dds_topic_descriptor_t* type,
            std::string_view topic, QosProfile profile, const QosOptions& options);

  // Removes and returns every available sample (valid data and instance-state changes).
  std::vector<RawSample> Take();
  // Waits until an unread sample is available; false at 'deadline'.
  bool WaitForData(Deadline deadline) const;
  [[nodiscard]] MatchedStatus Matched() const;
  bool WaitForWriters(std::uint32_t count, Deadline deadline) const;
  [[nodiscard]] dds_entity_t handle() const { return reader_.handle(); }
  [[nodiscard]] dds_entity_t data_condition() const { return unread_.handle(); }
  [[nodiscard]] const std::string& topic_name() const { return name_; }
  [[nodiscard]] std::string_view type_name() const { return type_->m_typename; }

 private:
  std::string name_;
  const dds_topic_descriptor_t* type_;
  dds_entity_t participant_;
  internal::OwnedHandle topic_;
  internal::OwnedHandle reader_;
  internal::OwnedHandle unread_;
};

class RawWriter {
 public:
  template <WireType T>
  RawWriter(const Participant& participant, const TopicDef<T>& topic,
            const QosOptions& options = {})
      : RawWriter(participant, WireTraits<T>::Descriptor(), topic.name, topic.profile, options) {}
  RawWriter(const Participant& participant, const dds_topic_descriptor_t* type,
            std::string_view topic, QosProfile profile, const QosOptions& options);
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;
  ~RawWriter();

  // Publishes 'cdr' (encapsulation header + body of a valid sample, as RawSample::cdr)
  // unchanged, stamped with 'source_timestamp_ns' (now if absent). Throws DdsError if Cyclone
  // refuses the bytes (e.g. not a sample of this type) or the write fails.
  void Write(std::span<const std::uint8_t> cdr,
             std::optional<std::int64_t> source_timestamp_ns = std::nullopt);
  [[nodiscard]] MatchedStatus Matched() const;
  bool WaitForReaders(std::uint32_t count, Deadline deadline) const;
  [[nodiscard]] dds_entity_t handle() const { return writer_.handle(); }
  [[nodiscard]] const std::string& topic_name() const { return name_; }

 private:
  std::string name_;
  internal::OwnedHandle topic_;
  internal::OwnedHandle writer_;
  ddsi_sertype* sertype_ = nullptr;  // the writer's own type: the bytes need no conversion
};

namespace internal {
// The type object Cyclone uses for 'type' in the domain of 'participant', with a reference the
// caller releases (ddsi_sertype_unref). RawWriter builds its samples with it (raw_cdr.cpp).
ddsi_sertype* DomainSertype(dds_entity_t participant, const dds_topic_descriptor_t* type);
}  // namespace internal

}  // namespace brids::dds
