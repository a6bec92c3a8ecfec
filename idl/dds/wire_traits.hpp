// The one mapping between the C++ value types (messages.hpp) and the idlc-generated C types;
// both sides and the conversions are generated from idl/wire/brids.idl at build time.
//
// WireTraits<T> for each message T gives:
//   CType          the generated C struct (brids_wire_<T>)
//   Descriptor()   its dds_topic_descriptor_t
//   ToC(v, c)      fills 'c' for dds_write; 'c' BORROWS v's strings and buffers (no
//                  allocation, _release = false): it is valid only while 'v' is alive and
//                  unchanged and until the next ToC of the same type on this thread
//                  (sequences of strings and structs borrow per-thread arrays); never freed.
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

#define BRIDS_DDS_DECLARE_WIRE_TRAITS(Value)                                                 \
  template <>                                                                                \
  struct WireTraits<wire::Value> {                                                           \
    using CType = brids_wire_##Value;                                                        \
    static const dds_topic_descriptor_t* Descriptor() { return &brids_wire_##Value##_desc; } \
    static void ToC(const wire::Value& value, CType& out);                                   \
    static wire::Value FromC(const CType& in);                                               \
  };
// One specialisation per topic type of the IDL (the X-list is generated from it).
BRIDS_WIRE_TOPIC_TYPES(BRIDS_DDS_DECLARE_WIRE_TRAITS)

#undef BRIDS_DDS_DECLARE_WIRE_TRAITS

// True for the types above.
template <typename T>
concept WireType = requires {
  typename WireTraits<T>::CType;
};

}  // namespace brids::dds
