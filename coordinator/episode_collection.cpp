#include "coordinator/episode_collection.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>

namespace brids::coordinator {
namespace {

std::string Fixed1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

}  // namespace

bool NeverObserved(const agents::EpisodeStats& s, std::uint32_t unobserved_frames) {
  return s.iterations == 0 && unobserved_frames > 0;
}

EpisodeCollection::EpisodeCollection(std::uint32_t episode, std::uint32_t agents,
                                     std::vector<std::uint32_t> taking_part, Timeouts timeouts,
                                     TimePoint started)
    : episode_(episode),
      agents_(agents),
      taking_part_(std::move(taking_part)),
      timeout_(timeouts.collect),
      stall_(timeouts.frame_stall, started) {}

void EpisodeCollection::Frame(std::uint32_t number, TimePoint now) {
  if (phase_ == Phase::kRunning) stall_.Frame(number, now);
}

void EpisodeCollection::EStop(bool engaged, TimePoint now) {
  if (phase_ == Phase::kRunning) stall_.EStop(engaged, now);
}

void EpisodeCollection::FinalFrame(const EpisodeOutcome& outcome, TimePoint now) {
  // The first one counts (a final frame written again is the same); none after a stall.
  if (outcome_ || Settled()) return;
  outcome_ = outcome;
  final_at_ = now;
}

void EpisodeCollection::Statistics(std::uint32_t agent, const agents::EpisodeStats& stats,
                                   std::uint32_t unobserved_frames, const std::string& remark) {
  if (Settled()) return;  // too late: what is recorded is settled
  stats_.insert_or_assign(agent, Stats{stats, unobserved_frames, remark});
}

void EpisodeCollection::Table(std::uint32_t agent, agents::QTable table) {
  if (Settled()) return;
  tables_.insert_or_assign(agent, std::move(table));
}

void EpisodeCollection::Partial(agents::PartialSum partial) {
  if (Settled() || partial.source_ids.empty()) return;
  for (auto it = partials_.begin(); it != partials_.end();) {
    const auto& ids = it->second.source_ids;
    const bool shares = std::any_of(ids.begin(), ids.end(), [&](auto id) {
      return std::find(partial.source_ids.begin(), partial.source_ids.end(), id) !=
             partial.source_ids.end();
    });
    it = shares ? partials_.erase(it) : std::next(it);
  }
  const std::uint32_t first = partial.source_ids.front();
  partials_.insert_or_assign(first, std::move(partial));
}

const agents::PartialSum* EpisodeCollection::PartialOf(std::uint32_t agent) const {
  for (const auto& [first, p] : partials_) {
    if (std::find(p.source_ids.begin(), p.source_ids.end(), agent) != p.source_ids.end()) return &p;
  }
  return nullptr;
}

bool EpisodeCollection::Eligible(std::uint32_t agent) const {
  const auto s = stats_.find(agent);
  return phase_ != Phase::kStalled && TakesPart(agent) && s != stats_.end() &&
         !NeverObserved(s->second.stats, s->second.unobserved_frames);
}

std::string EpisodeCollection::Breaks(const agents::PartialSum& p) const {
  for (const std::uint32_t id : p.source_ids) {
    if (!Eligible(id)) return "agent " + std::to_string(id);
  }
  return "";
}

bool EpisodeCollection::HasTable(std::uint32_t agent) const {
  if (const agents::PartialSum* p = PartialOf(agent); p != nullptr && Breaks(*p).empty())
    return true;
  return tables_.count(agent) != 0;
}

void EpisodeCollection::Gone(std::uint32_t agent) {
  if (!Settled()) gone_.insert(agent);
}

bool EpisodeCollection::Settled() const {
  return phase_ == Phase::kComplete || phase_ == Phase::kTimedOut || phase_ == Phase::kStalled;
}

bool EpisodeCollection::TakesPart(std::uint32_t agent) const {
  return std::find(taking_part_.begin(), taking_part_.end(), agent) != taking_part_.end();
}

std::string EpisodeCollection::Missing(std::uint32_t agent) const {
  const bool stats = stats_.count(agent) != 0;
  // A partial sum holding its table counts while it is incomplete (its other sources may
  // still come); whether it is usable is decided when the episode is settled (Scored).
  const bool table = tables_.count(agent) != 0 || PartialOf(agent) != nullptr;
  if (stats && table) return "";
  if (!stats && !table) return "statistics and Q-table";
  return stats ? "Q-table" : "statistics";
}

EpisodeCollection::Phase EpisodeCollection::Update(TimePoint now) {
  if (Settled()) return phase_;
  if (!outcome_) return phase_ = stall_.Stalled(now) ? Phase::kStalled : Phase::kRunning;
  const bool all_in = std::all_of(taking_part_.begin(), taking_part_.end(), [&](auto id) {
    return Missing(id).empty() || gone_.count(id) != 0;
  });
  if (all_in) return phase_ = Phase::kComplete;
  if (now >= *deadline()) return phase_ = Phase::kTimedOut;
  return phase_ = Phase::kCollecting;
}

std::optional<EpisodeCollection::TimePoint> EpisodeCollection::deadline() const {
  if (!outcome_) return phase_ == Phase::kRunning ? stall_.deadline() : std::nullopt;
  return final_at_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout_);
}

bool EpisodeCollection::Scored(std::uint32_t agent) const {
  return Eligible(agent) && HasTable(agent);
}

std::vector<Contribution> EpisodeCollection::Contributions() const {
  std::vector<Contribution> out;
  for (std::uint32_t id = 1; id <= agents_; ++id) {
    if (!Scored(id)) continue;
    const agents::PartialSum* p = PartialOf(id);
    const bool in_partial = p != nullptr && Breaks(*p).empty();
    out.push_back({id, in_partial ? nullptr : &tables_.at(id), stats_.at(id).stats, 0.0});
  }
  return out;
}

std::vector<agents::PartialSum> EpisodeCollection::Partials() const {
  std::vector<agents::PartialSum> out;
  if (phase_ == Phase::kStalled) return out;
  for (const auto& [first, p] : partials_) {
    if (Breaks(p).empty()) out.push_back(p);
  }
  return out;
}

std::vector<AbsentAgent> EpisodeCollection::Absent() const {
  std::vector<AbsentAgent> out;
  for (std::uint32_t id = 1; id <= agents_; ++id) {
    if (Scored(id)) continue;
    std::string why;
    const std::string missing = Missing(id);
    if (!TakesPart(id)) {
      why = "it was down when the episode started (not listed in its START)";
    } else if (phase_ == Phase::kStalled) {
      why = "the episode stalled before its final frame (no new frame for " +
            Fixed1(stall_.timeout().count()) +
            " s, runtime.frame_stall_timeout_s), so no one is scored";
    } else if (missing.empty() && Eligible(id)) {
      // Its table is only in a partial sum with a source that is not scored.
      const agents::PartialSum& p = *PartialOf(id);
      why = "its table came only in the partial sum of agents " +
            std::to_string(p.source_ids.front()) + ".." + std::to_string(p.source_ids.back()) +
            " (sharing.partial_sums), which also holds " + Breaks(p) +
            "'s, not scored this episode; a partial sum cannot be split";
    } else if (missing.empty()) {
      const Stats& s = stats_.at(id);
      why = "no observation: " + (s.remark.empty() ? "it saw nothing in the episode" : s.remark);
    } else if (gone_.count(id) != 0) {
      why = "its process is gone (its statistics writer lost liveliness) before it sent its " +
            missing;
    } else {
      why = "no " + missing + " within " + Fixed1(timeout_.count()) +
            " s of the final frame (runtime.collect_timeout_s)";
    }
    out.push_back({id, why});
  }
  return out;
}

EpisodeRecord EpisodeCollection::Record(std::uint64_t seed, const std::string& strategy,
                                        const EpisodeCoordinator::Outcome& out,
                                        std::uint32_t interrupted_attempts) const {
  EpisodeRecord r;
  r.episode = episode_;
  r.seed = seed;
  r.strategy = strategy;
  if (outcome_) {
    r.arrival_iteration = outcome_->arrival_iteration;
    r.iterations = outcome_->iterations;
    r.mean_goal_distance_mm = outcome_->mean_goal_distance_mm;
  } else {
    r.iterations = stall_.newest().value_or(0);  // stalled: the frames it got
  }
  r.shared = !out.merged.empty();
  r.agents = out.agents;
  for (AgentOutcome& a : r.agents) {
    const Stats& s = stats_.at(a.agent_id);
    a.unobserved_frames = s.unobserved_frames;
    a.remark = s.remark;
  }
  r.interrupted_attempts = interrupted_attempts;
  for (const AbsentAgent& a : Absent()) {
    r.absent_agent_ids.push_back(a.agent_id);
    r.absent_reasons.push_back(a.reason);
  }
  return r;
}

std::string EpisodeCollection::Waiting(TimePoint now) const {
  const std::string episode = "Episode " + std::to_string(episode_);
  if (!outcome_) {
    const std::string newest = stall_.newest()
                                   ? "frame " + std::to_string(*stall_.newest()) + " is its newest"
                                   : "no frame of it yet";
    const std::string limit =
        "runtime.frame_stall_timeout_s " + Fixed1(stall_.timeout().count()) + " s";
    if (!stall_.deadline()) {
      return episode + " is waiting for its final frame (" + newest +
             "; an e-stop is engaged, so " + limit + " does not run).";
    }
    const double left = std::chrono::duration<double>(*stall_.deadline() - now).count();
    return episode + " is waiting for its final frame (" + newest + "; " +
           Fixed1(std::max(0.0, left)) + " s left of " + limit + ").";
  }
  std::string who;
  for (std::uint32_t id : taking_part_) {
    const std::string missing = Missing(id);
    if (missing.empty() || gone_.count(id) != 0) continue;
    who += (who.empty() ? "" : ", ") + ("agent " + std::to_string(id) + "'s " + missing);
  }
  const double left = std::chrono::duration<double>(*deadline() - now).count();
  return episode + " has its final frame and waits for " + (who.empty() ? "nothing" : who) + " (" +
         Fixed1(std::max(0.0, left)) + " s left of runtime.collect_timeout_s " +
         Fixed1(timeout_.count()) + " s).";
}

}  // namespace brids::coordinator
