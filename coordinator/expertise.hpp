// The fuzzy expertise score of a learner after an episode (thesis sec. 3.5, table 3.2,
// deploy/fuzzy/expertise.fis): inputs eq. 3.1-3.3, output a score in [0, 1].
#pragma once

#include <filesystem>
#include <memory>
#include <optional>

#include "agents/fuzzy/fis_cache.hpp"
#include "agents/learning/learner.hpp"

namespace brids::coordinator {

class ExpertiseScorer {
 public:
  // Loads the FIS (once per process and file content: fuzzy::LoadShared); throws
  // fuzzy::FuzzyError naming the file (it must have the 3 inputs avg_reward, positive_fraction,
  // abs_avg_reward). FUZZYLITE evaluates an own copy of the fuzzylite engine, COMPILED the
  // shared compiled evaluator of the same file (sharing.expertise_engine).
  explicit ExpertiseScorer(const std::filesystem::path& fis_file,
                           config::Reward::Engine engine = config::Reward::FUZZYLITE);
  // A finite score in [0, 1]. Throws fuzzy::FuzzyError for non-finite inputs.
  [[nodiscard]] double Score(const agents::EpisodeStats& stats) const;
  [[nodiscard]] double Score(double avg_reward, double positive_fraction,
                             double abs_avg_reward) const;

 private:
  std::shared_ptr<const fuzzy::FuzzySystem> system_;    // the shared load (names the file)
  std::optional<fuzzy::FuzzySystem> fuzzylite_;         // FUZZYLITE: an own (non-re-entrant) copy
  std::shared_ptr<const fuzzy::CompiledFis> compiled_;  // COMPILED
};

}  // namespace brids::coordinator
