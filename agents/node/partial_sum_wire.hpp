// The wire form of a partial sum (wire::PartialQTable, brids/qtable_partial) and the checks a
// receiver makes before using one.
#pragma once

#include <string>

#include "agents/node/partial_sum.hpp"
#include "idl/dds/messages.hpp"

namespace brids::agents {

wire::PartialQTable ToWire(const PartialSum& p, const std::string& strategy);
// The partial of a received sample, checked: its strategy must have kind 'kind', its shape be
// 'states' x 'actions', its sources ascending and unique, within 1..agents, every array of the
// right size and finite. Throws std::invalid_argument with one line naming the first source.
PartialSum FromWire(const wire::PartialQTable& msg, PartialKind kind, std::uint32_t states,
                    std::uint32_t actions, std::uint32_t agents);

}  // namespace brids::agents
