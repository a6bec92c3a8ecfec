// Saved Q-tables on disk (idl/record/policy.proto, brids.record.Policy): what evaluation mode
// loads and what a run leaves behind (run.out_dir/policy_agent<N>.pb). A plain library: no
// DDS, no clock.
#pragma once

#include <filesystem>
#include <string>

#include "agents/learning/learner.hpp"
#include "agents/learning/q_table.hpp"
#include "idl/config/config_loader.hpp"

namespace brids::agents {

struct PolicyProvenance {
  std::int32_t agent_id = 0;  // 0 = merged / unknown
  std::uint32_t episode = 0;  // the last episode folded into the table
  std::uint64_t seed = 0;     // run.seed
  std::string strategy;
  std::string config_file;
  std::string state_frame;  // learning.state.frame's name
};

// The provenance of agent 'agent_id''s table after 'episode' in the run of 'cfg'.
PolicyProvenance ProvenanceOf(const config::LoadedConfig& cfg, std::int32_t agent_id,
                              std::uint32_t episode);

// Writes 'table' (values and visits) as a binary Policy to 'path', creating its directory;
// the file is replaced atomically and durably (record::WriteFileAtomically: temp file, fsync,
// rename), so it is also the agent's checkpoint. Throws std::runtime_error naming the file.
// 'memory' (optional): the learner's replay state, for a checkpoint.
void SavePolicy(const std::filesystem::path& path, const QTable& table, const PolicyProvenance& p,
                const ReplayMemory* memory = nullptr);

// Reads a Policy (binary or text format) and checks it: a known schema version, the shape
// 'states' x 'actions' of the configured spaces, sizes consistent, values finite. Throws
// config::ConfigError with a one-line reason naming the file. 'provenance' (optional) gets
// the file's provenance; 'memory' (optional) its replay state, every remembered transition
// checked against the shape (state, action and next state in range, reward finite).
QTable LoadPolicy(const std::filesystem::path& path, std::uint32_t states, std::uint32_t actions,
                  PolicyProvenance* provenance = nullptr, ReplayMemory* memory = nullptr);

// Whether a checkpoint with provenance 'saved' belongs to the run 'current' describes (same
// agent, seed, strategy, config file and state frame; the episode is not compared).
bool SameRun(const PolicyProvenance& saved, const PolicyProvenance& current);

// The policy file of agent 'agent_id' for a configured pattern: every "{agent}" replaced by
// the id (one file for all agents without it).
std::string PolicyPathFor(const std::string& pattern, std::int32_t agent_id);

}  // namespace brids::agents
