#include "coordinator/checkpoint.hpp"

#include <cstring>

#include "idl/record/checkpoint.pb.h"
#include "idl/record/durable_file.hpp"

namespace brids::coordinator {
namespace {

constexpr std::uint32_t kCheckpointSchemaVersion = 1;

void ToProto(const RunIdentity& r, record::CheckpointRun& p) {
  p.set_config_file(r.config_file);
  p.set_seed(r.seed);
  p.set_strategy(r.strategy);
  p.set_agents(r.agents);
  p.set_iterations(r.iterations);
  p.set_episodes(r.episodes);
}
RunIdentity FromProto(const record::CheckpointRun& p) {
  return {p.config_file(), p.seed(), p.strategy(), p.agents(), p.iterations(), p.episodes()};
}

record::CoordinatorCheckpoint ToProto(const RunIdentity& run, const CheckpointedEpisode& e) {
  record::CoordinatorCheckpoint p;
  p.set_schema_version(kCheckpointSchemaVersion);
  ToProto(run, *p.mutable_run());
  const EpisodeRecord& r = e.record;
  p.set_episode(r.episode);
  p.set_episode_seed(r.seed);
  p.set_strategy(r.strategy);
  p.set_arrived(r.arrival_iteration.has_value());
  p.set_arrival_iteration(r.arrival_iteration.value_or(0));
  p.set_iterations(r.iterations);
  p.set_mean_goal_distance_mm(r.mean_goal_distance_mm);
  p.set_shared(r.shared);
  for (const AgentOutcome& a : r.agents) {
    record::CheckpointAgent& q = *p.add_agents();
    q.set_agent_id(a.agent_id);
    q.set_iterations(a.stats.iterations);
    q.set_sum_reward(a.stats.sum_reward);
    q.set_sum_abs_reward(a.stats.sum_abs_reward);
    q.set_sum_positive(a.stats.sum_positive);
    q.set_sum_negative(a.stats.sum_negative);
    q.set_nonnegative(a.stats.nonnegative);
    q.set_score(a.score);
    q.set_weight(a.weight);
    q.set_unobserved_frames(a.unobserved_frames);
    q.set_remark(a.remark);
  }
  for (auto id : r.absent_agent_ids) p.add_absent_agent_ids(id);
  for (const std::string& why : r.absent_reasons) p.add_absent_reasons(why);
  p.set_interrupted_attempts(r.interrupted_attempts);
  for (const MergedTable& m : e.merged) {
    record::CheckpointMerged& q = *p.add_merged();
    q.set_target_agent_id(m.target_agent_id);
    for (auto id : m.source_ids) q.add_source_ids(id);
    for (double w : m.weights) q.add_weights(w);
    q.set_n_states(static_cast<std::uint32_t>(m.values.rows()));
    q.set_n_actions(static_cast<std::uint32_t>(m.values.cols()));
    q.mutable_values()->Add(m.values.data(), m.values.data() + m.values.size());
  }
  return p;
}

// The episode of 'p'; "" or why it cannot be loaded.
std::string FromProto(const record::CoordinatorCheckpoint& p, CheckpointedEpisode& e) {
  if (p.schema_version() != kCheckpointSchemaVersion) {
    return "schema_version " + std::to_string(p.schema_version()) + " (known: 1)";
  }
  EpisodeRecord& r = e.record;
  r.episode = p.episode();
  r.seed = p.episode_seed();
  r.strategy = p.strategy();
  if (p.arrived()) r.arrival_iteration = p.arrival_iteration();
  r.iterations = p.iterations();
  r.mean_goal_distance_mm = p.mean_goal_distance_mm();
  r.shared = p.shared();
  for (const record::CheckpointAgent& q : p.agents()) {
    AgentOutcome a;
    a.agent_id = q.agent_id();
    a.stats.iterations = q.iterations();
    a.stats.sum_reward = q.sum_reward();
    a.stats.sum_abs_reward = q.sum_abs_reward();
    a.stats.sum_positive = q.sum_positive();
    a.stats.sum_negative = q.sum_negative();
    a.stats.nonnegative = q.nonnegative();
    a.score = q.score();
    a.weight = q.weight();
    a.unobserved_frames = q.unobserved_frames();
    a.remark = q.remark();
    r.agents.push_back(a);
  }
  r.absent_agent_ids.assign(p.absent_agent_ids().begin(), p.absent_agent_ids().end());
  r.absent_reasons.assign(p.absent_reasons().begin(), p.absent_reasons().end());
  r.interrupted_attempts = p.interrupted_attempts();
  for (const record::CheckpointMerged& q : p.merged()) {
    const auto cells = static_cast<std::size_t>(q.n_states()) * q.n_actions();
    if (static_cast<std::size_t>(q.values_size()) != cells ||
        q.weights_size() != q.source_ids_size()) {
      return "merged table for agent " + std::to_string(q.target_agent_id()) +
             " has inconsistent sizes";
    }
    MergedTable m;
    m.target_agent_id = q.target_agent_id();
    m.source_ids.assign(q.source_ids().begin(), q.source_ids().end());
    m.weights.assign(q.weights().begin(), q.weights().end());
    m.values.resize(q.n_states(), q.n_actions());
    std::copy(q.values().begin(), q.values().end(), m.values.data());
    e.merged.push_back(std::move(m));
  }
  return "";
}

}  // namespace

RunIdentity RunIdentity::Of(const config::LoadedConfig& cfg) {
  const config::Config& c = cfg.config;
  return {cfg.file.string(),    c.run().seed(),           c.sharing().strategy(),
          c.episode().agents(), c.episode().iterations(), c.episode().episodes()};
}

void ResetCheckpoint(const std::filesystem::path& file) {
  record::WriteFileAtomically(file, std::string_view(kCheckpointMagic, sizeof kCheckpointMagic));
}

void AppendCheckpoint(const std::filesystem::path& file, const RunIdentity& run,
                      const CheckpointedEpisode& episode) {
  record::AppendDurably(file, record::FrameBytes(ToProto(run, episode).SerializeAsString()));
}

Checkpoint LoadCheckpoint(const std::filesystem::path& file, const RunIdentity& run,
                          const std::function<void(const std::string&)>& warn) {
  Checkpoint out;
  auto warning = [&](std::uint64_t at, const std::string& why) {
    out.warnings.push_back(file.string() + ": offset " + std::to_string(at) + ": " + why);
    if (warn) warn(out.warnings.back());
  };
  if (!std::filesystem::exists(file)) return out;
  const std::string data = record::ReadWholeFile(file);
  if (data.size() < sizeof kCheckpointMagic ||
      std::memcmp(data.data(), kCheckpointMagic, sizeof kCheckpointMagic) != 0) {
    warning(0, "not a BRIDS coordinator checkpoint (no BRIDSCKP magic): nothing loaded");
    return out;
  }
  std::uint64_t at = sizeof kCheckpointMagic;
  while (true) {
    std::string payload, why;
    std::uint64_t next = 0;
    const record::FrameResult got = record::CheckFrame(data, at, payload, next, why);
    if (got == record::FrameResult::kEnd) break;
    if (got != record::FrameResult::kOk) {
      next = record::ResyncFrame(data, at + 1);
      warning(at, why + ": record skipped, not loaded (" + std::to_string(next - at) + " bytes)");
      at = next;
      continue;
    }
    record::CoordinatorCheckpoint p;
    CheckpointedEpisode e;
    std::string bad;
    if (!p.ParseFromString(payload)) {
      bad = "the record does not decode";
    } else if (!(FromProto(p.run()) == run)) {
      bad = "a record of another run (config " + p.run().config_file() + ", seed " +
            std::to_string(p.run().seed()) + ", strategy " + p.run().strategy() + ")";
    } else if (bad = FromProto(p, e); bad.empty() && e.record.episode != out.episodes.size() + 1) {
      bad = "episode " + std::to_string(e.record.episode) + " where episode " +
            std::to_string(out.episodes.size() + 1) + " was due";
    }
    if (bad.empty()) {
      out.episodes.push_back(std::move(e));
    } else {
      warning(at, bad + ": not loaded");
    }
    at = next;
  }
  return out;
}

}  // namespace brids::coordinator
