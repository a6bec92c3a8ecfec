// Sharing within an episode (sharing.every_iterations = K > 0, issue 20): besides the merge
// after the episode, the coordinator scores and merges every K iterations of an episode that
// shares (EpisodeCoordinator::SharesWithin), each learner's expertise scored on the window of
// rewards since the last merge. SharingWindow turns the learners' statistics of the episode so
// far into those windows; the merge itself is EpisodeCoordinator::FinishEpisode's.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/learning/learner.hpp"
#include "coordinator/merge.hpp"

namespace brids::coordinator {

// The statistics of the rewards in 'now' that were not yet in 'before' ('before' an earlier
// state of the same accumulation): sums and counts subtracted.
agents::EpisodeStats StatsSince(const agents::EpisodeStats& now,
                                const agents::EpisodeStats& before);

class SharingWindow {
 public:
  // For 'agents' learners (contributions always come in the same agent order).
  explicit SharingWindow(std::size_t agents);
  // A new episode: every window starts empty.
  void Restart();
  // Replaces each contribution's statistics (the learner's episode so far) with its window
  // since the last Close of this episode (the whole episode so far after Restart) and starts
  // the next window there. Throws std::invalid_argument for a different number of learners.
  std::vector<Contribution> Close(std::vector<Contribution> so_far);

 private:
  std::vector<agents::EpisodeStats> at_last_close_;
};

}  // namespace brids::coordinator
