// Conversions between the learning library's types and the wire contract, with the checks
// a receiver must make (shape, finiteness) before anything is applied.
#pragma once

#include <string>

#include "agents/learning/learner.hpp"
#include "idl/dds/messages.hpp"

namespace brids::agents {

wire::QTable ToWire(std::int32_t agent_id, std::uint32_t episode, const QTable& table);
wire::EpisodeStats ToWire(std::int32_t agent_id, std::uint32_t episode, const EpisodeStats& s);

// The table of a received sample. Throws std::invalid_argument with a one-line reason naming
// the agent (wrong shape for 'states' x 'actions', inconsistent sizes, non-finite values).
QTable FromWire(const wire::QTable& msg, std::uint32_t states, std::uint32_t actions);
// Values of a merged table for the receiving learner; same checks.
QTable::Values MergedValues(const wire::MergedQTable& msg, std::uint32_t states,
                            std::uint32_t actions);
// Statistics of a received sample (exactly the sender's sums). Throws std::invalid_argument
// for non-finite or inconsistent values.
EpisodeStats FromWire(const wire::EpisodeStats& msg);
// 'v' (a table's values as the wire carries them, row-major) as a states x actions table;
// std::invalid_argument "<what> from agent <id>: ..." for another count of values or a
// non-finite one (naming its state and action).
QTable::Values CheckedValues(const std::string& what, std::int32_t id, const std::vector<double>& v,
                             std::uint32_t states, std::uint32_t actions);

}  // namespace brids::agents
