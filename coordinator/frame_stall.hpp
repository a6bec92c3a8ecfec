// The deadline on an episode's frames (runtime.frame_stall_timeout_s): an episode whose frame
// writer (the simulator or the tracker) is alive but publishes no new frame for that long,
// while no e-stop is engaged, has stalled. A plain library (no DDS, no clock: the caller passes
// the time); EpisodeCollection owns one per episode.
//
// The clock runs from the episode's START and restarts on every new frame (the first, or one
// numbered above the newest: a frame written again is no progress). An engaged e-stop stops it
// (a lockstep simulator holds its frame while brids/estop is latched, so silence then is
// legitimate, however long); a release restarts it with the whole timeout.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>

namespace brids::coordinator {

class FrameStallClock {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;

  FrameStallClock(std::chrono::duration<double> timeout, TimePoint started);

  // A frame numbered 'number' arrived at 'now'; true when it is new (the clock restarted).
  bool Frame(std::uint32_t number, TimePoint now);
  // The e-stop as of 'now': engaging stops the clock, releasing restarts it.
  void EStop(bool engaged, TimePoint now);

  [[nodiscard]] bool Stalled(TimePoint now) const;
  // When it stalls if nothing arrives (nullopt while the e-stop is engaged).
  [[nodiscard]] std::optional<TimePoint> deadline() const;
  [[nodiscard]] std::optional<std::uint32_t> newest() const { return newest_; }
  [[nodiscard]] bool estopped() const { return estopped_; }
  [[nodiscard]] std::chrono::duration<double> timeout() const { return timeout_; }

 private:
  std::chrono::duration<double> timeout_;
  TimePoint since_;  // the START, the newest frame or the release, whichever came last
  bool estopped_ = false;
  std::optional<std::uint32_t> newest_;
};

}  // namespace brids::coordinator
