#include "coordinator/frame_stall.hpp"

namespace brids::coordinator {

FrameStallClock::FrameStallClock(std::chrono::duration<double> timeout, TimePoint started)
    : timeout_(timeout), since_(started) {}

bool FrameStallClock::Frame(std::uint32_t number, TimePoint now) {
  if (newest_ && number <= *newest_) return false;
  newest_ = number;
  since_ = now;
  return true;
}

void FrameStallClock::EStop(bool engaged, TimePoint now) {
  if (estopped_ && !engaged) since_ = now;  // released: the whole timeout again
  estopped_ = engaged;
}

std::optional<FrameStallClock::TimePoint> FrameStallClock::deadline() const {
  if (estopped_) return std::nullopt;
  return since_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout_);
}

bool FrameStallClock::Stalled(TimePoint now) const {
  const auto d = deadline();
  return d && now >= *d;
}

}  // namespace brids::coordinator
