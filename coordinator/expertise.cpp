#include "coordinator/expertise.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace brids::coordinator {

ExpertiseScorer::ExpertiseScorer(const std::filesystem::path& fis_file,
                                 config::Reward::Engine engine) {
  fuzzy::SharedFis fis = fuzzy::LoadShared(fis_file, engine == config::Reward::COMPILED);
  if (fis.system->input_count() != 3) {
    throw fuzzy::FuzzyError(fis_file.string() +
                            ": the expertise system needs 3 inputs (avg_reward, "
                            "positive_fraction, abs_avg_reward), found " +
                            std::to_string(fis.system->input_count()));
  }
  if (engine == config::Reward::COMPILED) {
    compiled_ = std::move(fis.compiled);
  } else {
    fuzzylite_.emplace(*fis.system);
  }
  system_ = std::move(fis.system);
}

double ExpertiseScorer::Score(const agents::EpisodeStats& stats) const {
  return Score(stats.average_reward(), stats.positive_fraction(), stats.abs_average_reward());
}

double ExpertiseScorer::Score(double avg_reward, double positive_fraction,
                              double abs_avg_reward) const {
  const std::array<double, 3> x{avg_reward, positive_fraction, abs_avg_reward};
  const double s = compiled_ ? compiled_->Evaluate(x) : fuzzylite_->Evaluate(x);
  if (!std::isfinite(s)) {
    throw fuzzy::FuzzyError(system_->file().string() + ": expertise score is not finite");
  }
  return std::clamp(s, 0.0, 1.0);
}

}  // namespace brids::coordinator
