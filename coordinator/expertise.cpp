#include "coordinator/expertise.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace brids::coordinator {

ExpertiseScorer::ExpertiseScorer(const std::filesystem::path& fis_file)
    : fis_(fuzzy::FuzzySystem::Load(fis_file)) {
  if (fis_.input_count() != 3) {
    throw fuzzy::FuzzyError(fis_file.string() +
                            ": the expertise system needs 3 inputs (avg_reward, "
                            "positive_fraction, abs_avg_reward), found " +
                            std::to_string(fis_.input_count()));
  }
}

double ExpertiseScorer::Score(const agents::EpisodeStats& stats) const {
  return Score(stats.average_reward(), stats.positive_fraction(), stats.abs_average_reward());
}

double ExpertiseScorer::Score(double avg_reward, double positive_fraction,
                              double abs_avg_reward) const {
  const std::array<double, 3> x{avg_reward, positive_fraction, abs_avg_reward};
  const double s = fis_.Evaluate(x);
  if (!std::isfinite(s)) {
    throw fuzzy::FuzzyError(fis_.file().string() + ": expertise score is not finite");
  }
  return std::clamp(s, 0.0, 1.0);
}

}  // namespace brids::coordinator
