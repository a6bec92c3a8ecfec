#include "idl/dds/wire_traits.hpp"

#include "idl/wire/wire_convert.hpp"  // generated from idl/wire/brids.idl

namespace brids::dds {

// Every topic type's conversions are the generated ones (idl/wire/gen_wire.py).
#define BRIDS_DDS_DEFINE_WIRE_TRAITS(Value)                                                   \
  void WireTraits<wire::Value>::ToC(const wire::Value& v, CType& c) { generated::ToC(v, c); } \
  wire::Value WireTraits<wire::Value>::FromC(const CType& c) { return generated::FromC(c); }
BRIDS_WIRE_TOPIC_TYPES(BRIDS_DDS_DEFINE_WIRE_TRAITS)
#undef BRIDS_DDS_DEFINE_WIRE_TRAITS

}  // namespace brids::dds

namespace brids::wire {
namespace {
std::string SizeMismatch(const char* what, std::size_t got, std::size_t want) {
  return std::string(what) + " has " + std::to_string(got) +
         " elements, n_states*n_actions=" + std::to_string(want);
}
}  // namespace

std::string ShapeError(const QTable& table) {
  const std::size_t want = std::size_t{table.n_states} * table.n_actions;
  if (table.n_states == 0 || table.n_actions == 0) return "n_states and n_actions must be > 0";
  if (table.values.size() != want) return SizeMismatch("values", table.values.size(), want);
  if (!table.visits.empty() && table.visits.size() != want) {
    return SizeMismatch("visits", table.visits.size(), want);
  }
  return "";
}

std::string ShapeError(const MergedQTable& table) {
  const std::size_t want = std::size_t{table.n_states} * table.n_actions;
  if (table.n_states == 0 || table.n_actions == 0) return "n_states and n_actions must be > 0";
  if (table.values.size() != want) return SizeMismatch("values", table.values.size(), want);
  if (table.source_ids.size() != table.weights.size()) {
    return "source_ids has " + std::to_string(table.source_ids.size()) + " elements, weights " +
           std::to_string(table.weights.size());
  }
  return "";
}

}  // namespace brids::wire
