// The fuzzy expertise score of a learner after an episode (thesis sec. 3.5, table 3.2,
// deploy/fuzzy/expertise.fis): inputs eq. 3.1-3.3, output a score in [0, 1].
#pragma once

#include <filesystem>

#include "agents/fuzzy/fuzzy_system.hpp"
#include "agents/learning/learner.hpp"

namespace brids::coordinator {

class ExpertiseScorer {
 public:
  // Loads the FIS; throws fuzzy::FuzzyError naming the file (it must have the 3 inputs
  // avg_reward, positive_fraction, abs_avg_reward).
  explicit ExpertiseScorer(const std::filesystem::path& fis_file);
  // A finite score in [0, 1]. Throws fuzzy::FuzzyError for non-finite inputs.
  [[nodiscard]] double Score(const agents::EpisodeStats& stats) const;
  [[nodiscard]] double Score(double avg_reward, double positive_fraction,
                             double abs_avg_reward) const;

 private:
  fuzzy::FuzzySystem fis_;
};

}  // namespace brids::coordinator
