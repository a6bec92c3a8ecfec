#include "agents/node/observation_tally.hpp"

#include <algorithm>

namespace brids::agents {

void ObservationTally::Begin(std::uint32_t episode) {
  *this = ObservationTally();
  episode_ = episode;
}

void ObservationTally::Frame(std::uint32_t frame, const std::string& missing) {
  if (last_frame_ && frame <= *last_frame_) return;
  last_frame_ = frame;
  ++frames_;
  if (missing.empty()) return;
  ++unobserved_;
  if (!first_unobserved_) first_unobserved_ = frame;
  if (std::find(missing_.begin(), missing_.end(), missing) == missing_.end()) {
    missing_.push_back(missing);
  }
}

std::string ObservationTally::Remark() const {
  if (unobserved_ == 0) return "";
  std::string what;
  for (std::size_t i = 0; i < missing_.size(); ++i) {
    what += (i == 0 ? "" : i + 1 == missing_.size() ? " or " : ", ") + missing_[i];
  }
  return "no fresh pose of " + what + " on " + std::to_string(unobserved_) + " of " +
         std::to_string(frames_) + " frames of episode " + std::to_string(episode_) +
         " (the first at frame " + std::to_string(*first_unobserved_) + ")";
}

}  // namespace brids::agents
