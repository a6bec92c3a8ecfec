// A set of ids written as runs: "1-3", "1+3+5-7". The one text form of a set of agent ids
// (brids_agent's log and --agent-ids echo, writer labels "agents 1-3", partial-sum labels).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace brids {

// 'ids' (ascending, no repeats) as runs joined by '+'; "" for none.
std::string IdRuns(const std::vector<std::int32_t>& ids);

}  // namespace brids
