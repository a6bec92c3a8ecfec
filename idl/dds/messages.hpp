// C++ value types of the wire contract. The types themselves are generated at build time
// from idl/wire/brids.idl (idl/wire/gen_wire.py -> idl/wire/wire_types.hpp): one struct per
// IDL struct, members in IDL order with the IDL's names, owning std::string / std::vector /
// std::array. Appending a member to the IDL is the only edit a new member needs (plus bumping
// WIRE_SCHEMA_VERSION and its line in idl/wire/schema_versions.txt, which a test checks);
// the C conversions (idl/dds/wire_traits.cpp), the recorder and the export follow from it.
//
// Enumerations keep the IDL's numeric values; a value a newer writer added is carried
// through unchanged (check with IsKnown() before switching on it).
//
// This header adds the hand-written helpers that are about meaning, not layout.
#pragma once

#include <algorithm>
#include <string>

#include "idl/wire/wire_types.hpp"

namespace brids::wire {

// MergedQTable::target_agent_id of a table shared by every learner in its source_ids (the
// strategies that give every learner the same merge: one sample instead of one per learner).
inline constexpr std::int32_t kSharedMergeTarget = 0;
// True if 'table' is the merged table of learner 'agent_id': its own (target 'agent_id') or
// the shared one (target kSharedMergeTarget) of an episode it contributed to.
inline bool IsMergedTableOf(const MergedQTable& table, std::int32_t agent_id) {
  return table.target_agent_id == agent_id ||
         (table.target_agent_id == kSharedMergeTarget &&
          std::find(table.source_ids.begin(), table.source_ids.end(), agent_id) !=
              table.source_ids.end());
}

// Shape checks for messages whose sizes travel separately from their data. Each returns ""
// when consistent, else a one-line reason ("values has 10 elements, n_states*n_actions=12").
std::string ShapeError(const QTable& table);
std::string ShapeError(const MergedQTable& table);

}  // namespace brids::wire
