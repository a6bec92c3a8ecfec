#include "coordinator/coordinator.hpp"

#include <algorithm>

#include "idl/core/random_stream.hpp"

namespace brids::coordinator {
namespace {

std::unique_ptr<MergeStrategy> StrategyFrom(const config::LoadedConfig& cfg) {
  try {
    return MakeMergeStrategy(cfg.config.sharing().strategy(), cfg.config.sharing());
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(cfg.file.string() + ": sharing.strategy: " + e.what());
  }
}

}  // namespace

EpisodeCoordinator::EpisodeCoordinator(const config::LoadedConfig& cfg)
    : run_seed_(cfg.config.run().seed()),
      period_(cfg.config.sharing().period_episodes()),
      every_(cfg.config.sharing().every_iterations()),
      scorer_(cfg.Resolve(cfg.config.sharing().expertise_fis_file()),
              cfg.config.sharing().expertise_engine()),
      strategy_(StrategyFrom(cfg)) {}

std::uint64_t EpisodeCoordinator::EpisodeSeed(std::uint32_t episode) const {
  return brids::EpisodeSeed(run_seed_, episode);
}

bool EpisodeCoordinator::SharesAfter(std::uint32_t episode) const { return episode % period_ == 0; }

bool EpisodeCoordinator::SharesWithin(std::uint32_t episode, std::uint32_t iteration,
                                      std::uint32_t iterations) const {
  return every_ > 0 && SharesAfter(episode) && iteration % every_ == 0 && iteration < iterations;
}

EpisodeCoordinator::Outcome EpisodeCoordinator::FinishEpisode(
    std::uint32_t episode, std::vector<Contribution> contributions,
    const std::vector<agents::PartialSum>& partials) const {
  Outcome out;
  for (Contribution& c : contributions) {
    c.score = scorer_.Score(c.stats);
    out.agents.push_back({c.agent_id, c.stats, c.score, 1.0});
  }
  if (!SharesAfter(episode)) return out;
  if (partials.empty()) {
    out.merged = strategy_->Merge(contributions);
  } else {
    std::vector<Contribution> flat;
    for (const Contribution& c : contributions) {
      if (c.table != nullptr) flat.push_back(c);
    }
    // One table for everyone (the strategies with partial sums are SameForAll).
    out.merged.assign(contributions.size(), MergeWithPartials(strategy_->name(), flat, partials));
    for (std::size_t i = 0; i < contributions.size(); ++i) {
      out.merged[i].target_agent_id = contributions[i].agent_id;
    }
  }
  // Agent i's weight in the merge it receives: for shared strategies the weight of its table
  // in the common merge; for wss its weight on its own table; for none 1.
  for (std::size_t i = 0; i < out.agents.size(); ++i) {
    const MergedTable& m = out.merged[i];
    const auto it = std::find(m.source_ids.begin(), m.source_ids.end(), out.agents[i].agent_id);
    out.agents[i].weight = m.weights[static_cast<std::size_t>(it - m.source_ids.begin())];
  }
  return out;
}

}  // namespace brids::coordinator
