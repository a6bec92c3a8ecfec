// The one mapping between the C++ value types (messages.hpp) and the idlc-generated C types.
//
// WireTraits<T> for each message T gives:
//   CType          the generated C struct (brids_wire_<T>)
//   Descriptor()   its dds_topic_descriptor_t
//   ToC(v, c)      fills 'c' for dds_write; 'c' BORROWS v's strings and buffers (no
//                  allocation, _release = false): it is valid only while 'v' is alive and
//                  unchanged, and must never be freed.
//   FromC(c)       deep-copies a sample (e.g. a loan) into an owning value; the C sample is
//                  not modified. Null strings/buffers with length 0 read as empty.
// Only Reader<T> / Writer<T> (entities.hpp) call these.
#pragma once

#include <dds/dds.h>

#include "idl/dds/messages.hpp"
#include "idl/wire/brids.h"

namespace brids::dds {

template <typename T>
struct WireTraits;  // specialised below for every message of the wire contract

#define BRIDS_DDS_DECLARE_WIRE_TRAITS(Value, CStruct)                             \
  template <>                                                                     \
  struct WireTraits<wire::Value> {                                                \
    using CType = CStruct;                                                        \
    static const dds_topic_descriptor_t* Descriptor() { return &CStruct##_desc; } \
    static void ToC(const wire::Value& value, CType& out);                        \
    static wire::Value FromC(const CType& in);                                    \
  }

BRIDS_DDS_DECLARE_WIRE_TRAITS(Pose, brids_wire_Pose);
BRIDS_DDS_DECLARE_WIRE_TRAITS(Frame, brids_wire_Frame);
BRIDS_DDS_DECLARE_WIRE_TRAITS(Action, brids_wire_Action);
BRIDS_DDS_DECLARE_WIRE_TRAITS(EStop, brids_wire_EStop);
BRIDS_DDS_DECLARE_WIRE_TRAITS(EpisodeControl, brids_wire_EpisodeControl);
BRIDS_DDS_DECLARE_WIRE_TRAITS(OperatorCommand, brids_wire_OperatorCommand);
BRIDS_DDS_DECLARE_WIRE_TRAITS(EpisodeStats, brids_wire_EpisodeStats);
BRIDS_DDS_DECLARE_WIRE_TRAITS(QTable, brids_wire_QTable);
BRIDS_DDS_DECLARE_WIRE_TRAITS(MergedQTable, brids_wire_MergedQTable);
BRIDS_DDS_DECLARE_WIRE_TRAITS(EpisodeRecord, brids_wire_EpisodeRecord);
BRIDS_DDS_DECLARE_WIRE_TRAITS(Telemetry, brids_wire_Telemetry);

#undef BRIDS_DDS_DECLARE_WIRE_TRAITS

// True for the types above.
template <typename T>
concept WireType = requires {
  typename WireTraits<T>::CType;
};

}  // namespace brids::dds
