#include "coordinator/sharing_window.hpp"

#include <stdexcept>
#include <string>

namespace brids::coordinator {

agents::EpisodeStats StatsSince(const agents::EpisodeStats& now,
                                const agents::EpisodeStats& before) {
  agents::EpisodeStats w;
  w.iterations = now.iterations - before.iterations;
  w.sum_reward = now.sum_reward - before.sum_reward;
  w.sum_abs_reward = now.sum_abs_reward - before.sum_abs_reward;
  w.sum_positive = now.sum_positive - before.sum_positive;
  w.sum_negative = now.sum_negative - before.sum_negative;
  w.nonnegative = now.nonnegative - before.nonnegative;
  return w;
}

SharingWindow::SharingWindow(std::size_t agents) : at_last_close_(agents) {}

void SharingWindow::Restart() {
  for (auto& s : at_last_close_) s = {};
}

std::vector<Contribution> SharingWindow::Close(std::vector<Contribution> so_far) {
  if (so_far.size() != at_last_close_.size()) {
    throw std::invalid_argument("sharing window: " + std::to_string(so_far.size()) +
                                " contributions for " + std::to_string(at_last_close_.size()) +
                                " learners");
  }
  for (std::size_t i = 0; i < so_far.size(); ++i) {
    const agents::EpisodeStats now = so_far[i].stats;
    so_far[i].stats = StatsSince(now, at_last_close_[i]);
    at_last_close_[i] = now;
  }
  return so_far;
}

}  // namespace brids::coordinator
