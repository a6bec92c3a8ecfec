// The learner ids one brids_agent process hosts: --agent-ids, and a launch entry's agent_ids
// (runtime.launch.node). A list of ids and inclusive ranges: "3", "1-50", "1,3,5-7". Pure (no
// DDS entity).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace brids::agents {

// The ids in 'text', ascending. Throws std::invalid_argument naming the list and the offending
// item ('"1,x": "x" is not an id ... .', to follow the flag or field it came from) for an empty
// list or item, a non-number, an id below 1, a range whose end is below its start, or an id listed
// twice.
std::vector<std::int32_t> ParseAgentIds(std::string_view text);

// 'ids' (ascending, as ParseAgentIds returns them) as runs joined by '+', e.g. "1-3" or
// "1+3+5-7": a launcher label and node name without commas (--only splits on them); the runs of
// the label of the process's brids/action writer (dds::AgentsLabel).
std::string AgentIdsLabel(const std::vector<std::int32_t>& ids);

}  // namespace brids::agents
