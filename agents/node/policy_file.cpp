#include "agents/node/policy_file.hpp"

#include <google/protobuf/text_format.h>

#include <cmath>
#include <stdexcept>

#include "idl/config/learning.pb.h"
#include "idl/core/file_bytes.hpp"
#include "idl/record/durable_file.hpp"
#include "idl/record/policy.pb.h"

namespace brids::agents {
namespace {
constexpr std::uint32_t kPolicySchemaVersion = 1;
}  // namespace

PolicyProvenance ProvenanceOf(const config::LoadedConfig& cfg, std::int32_t agent_id,
                              std::uint32_t episode) {
  return {agent_id,
          episode,
          cfg.config.run().seed(),
          cfg.config.sharing().strategy(),
          cfg.file.string(),
          config::StateSpace::BearingFrame_Name(cfg.config.learning().state().frame())};
}

void SavePolicy(const std::filesystem::path& path, const QTable& table, const PolicyProvenance& p,
                const ReplayMemory* memory) {
  record::Policy policy;
  policy.set_schema_version(kPolicySchemaVersion);
  policy.set_agent_id(p.agent_id);
  policy.set_episode(p.episode);
  policy.set_n_states(table.states());
  policy.set_n_actions(table.actions());
  const auto& v = table.values();
  policy.mutable_values()->Add(v.data(), v.data() + v.size());
  const auto& n = table.visit_counts();
  policy.mutable_visits()->Add(n.data(), n.data() + n.size());
  policy.set_seed(p.seed);
  policy.set_strategy(p.strategy);
  policy.set_config_file(p.config_file);
  policy.set_state_frame(p.state_frame);
  if (memory) {
    for (const auto& episode : memory->episodes) {
      auto* e = policy.add_memory();
      for (const Transition& t : episode) {
        auto* out = e->add_transitions();
        out->set_state(t.state);
        out->set_action(t.action);
        out->set_reward(t.reward);
        if (t.next) out->set_next_state(*t.next);
      }
    }
    // Only when due: a learner without replay writes the same bytes as before (and as the
    // in-process runner, which saves the table alone).
    if (memory->replay_after_merge_due) policy.set_replay_after_merge_due(true);
  }
  try {
    record::WriteFileAtomically(path, policy.SerializeAsString());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + " (writing the policy)");
  }
}

bool SameRun(const PolicyProvenance& saved, const PolicyProvenance& current) {
  return saved.agent_id == current.agent_id && saved.seed == current.seed &&
         saved.strategy == current.strategy && saved.config_file == current.config_file &&
         saved.state_frame == current.state_frame;
}

QTable LoadPolicy(const std::filesystem::path& path, std::uint32_t states, std::uint32_t actions,
                  PolicyProvenance* provenance, ReplayMemory* memory) {
  auto fail = [&](const std::string& why) {
    return config::ConfigError(path.string() + ": policy: " + why);
  };
  const std::optional<std::string> read = ReadFileBytes(path);
  if (!read) throw fail("cannot open the file");
  const std::string& bytes = *read;
  record::Policy policy;
  if (!policy.ParseFromString(bytes) &&
      !google::protobuf::TextFormat::ParseFromString(bytes, &policy)) {
    throw fail("not a brids.record.Policy (neither binary nor text format)");
  }
  if (policy.schema_version() != kPolicySchemaVersion) {
    throw fail("schema_version " + std::to_string(policy.schema_version()) + " (known: 1)");
  }
  if (policy.n_states() != states || policy.n_actions() != actions) {
    throw fail("shape " + std::to_string(policy.n_states()) + " x " +
               std::to_string(policy.n_actions()) + " does not match the configured " +
               std::to_string(states) + " states x " + std::to_string(actions) + " actions");
  }
  const auto cells = static_cast<int>(states * actions);
  if (policy.values_size() != cells) {
    throw fail("values has " + std::to_string(policy.values_size()) + " elements, " +
               std::to_string(cells) + " expected");
  }
  if (policy.visits_size() != 0 && policy.visits_size() != cells) {
    throw fail("visits has " + std::to_string(policy.visits_size()) + " elements, 0 or " +
               std::to_string(cells) + " expected");
  }
  QTable table(states, actions);
  QTable::Values values(states, actions);
  for (int i = 0; i < cells; ++i) {
    if (!std::isfinite(policy.values(i))) {
      throw fail("value " + std::to_string(i) + " is not finite");
    }
    values.data()[i] = policy.values(i);
  }
  table.SetValues(values);
  if (policy.visits_size() == cells) {
    QTable::Visits visits(states, actions);
    for (int i = 0; i < cells; ++i) visits.data()[i] = policy.visits(i);
    table.SetVisits(visits);
  }
  if (memory) {
    ReplayMemory m;
    for (int e = 0; e < policy.memory_size(); ++e) {
      auto& episode = m.episodes.emplace_back();
      for (int i = 0; i < policy.memory(e).transitions_size(); ++i) {
        const auto& t = policy.memory(e).transitions(i);
        const std::string at =
            "memory episode " + std::to_string(e) + " transition " + std::to_string(i) + ": ";
        if (t.state() >= states || t.action() >= actions ||
            (t.has_next_state() && t.next_state() >= states)) {
          throw fail(at + "state " + std::to_string(t.state()) + ", action " +
                     std::to_string(t.action()) +
                     (t.has_next_state() ? ", next state " + std::to_string(t.next_state()) : "") +
                     " outside the configured " + std::to_string(states) + " states x " +
                     std::to_string(actions) + " actions");
        }
        if (!std::isfinite(t.reward())) throw fail(at + "the reward is not finite");
        episode.push_back({t.state(), t.action(), t.reward(),
                           t.has_next_state() ? std::optional<std::uint32_t>(t.next_state())
                                              : std::nullopt});
      }
    }
    m.replay_after_merge_due = policy.replay_after_merge_due();
    *memory = std::move(m);
  }
  if (provenance) {
    *provenance = {policy.agent_id(), policy.episode(),     policy.seed(),
                   policy.strategy(), policy.config_file(), policy.state_frame()};
  }
  return table;
}

std::string PolicyPathFor(const std::string& pattern, std::int32_t agent_id) {
  std::string out = pattern;
  const std::string key = "{agent}";
  for (auto at = out.find(key); at != std::string::npos; at = out.find(key, at)) {
    out.replace(at, key.size(), std::to_string(agent_id));
  }
  return out;
}

}  // namespace brids::agents
