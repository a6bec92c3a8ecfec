// brids/frame and brids/frame_sampled, written together by the node that writes frames (the
// simulator; in the loop, the tracker).
//
// brids/frame carries every frame: the lockstep's path (the agents act on each one) and whoever
// must see them all (the recorder, tests). brids/frame_sampled carries what the nodes off that
// path need (the coordinator: its stall clock, an episode's start and its outcome): each
// episode's first frame, every final one (terminated or truncated), and otherwise the first
// frame written 'period' or more after the last one sampled. A lockstep run steps 10-20
// thousand frames a second; every reader of brids/frame costs the writer one datagram a frame
// and its own process one wake-up, on the same two cores as the frame's path. The coordinator
// used to thin the frames itself (a topic filter on its receive thread), after both were paid:
// the 3-agent frame took 66 us against 49 us with it on brids/frame_sampled
// (tests/bench/README.md "2026-12-24: the coordinator off the frame's path").
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>

#include "idl/dds/node_runtime.hpp"

namespace brids::dds {

// Which frames go on brids/frame_sampled. Thread-safe; no DDS, no clock (the caller passes it).
class FrameSampling {
 public:
  explicit FrameSampling(std::chrono::nanoseconds period) : period_(period) {}

  // Kept: a final frame; the first frame of an episode other than the last kept one's; a frame
  // 'period' or more after the last kept one.
  bool Keep(std::uint32_t episode, bool final, std::chrono::steady_clock::time_point now);

  [[nodiscard]] std::chrono::nanoseconds period() const { return period_; }

 private:
  std::chrono::nanoseconds period_;
  std::mutex mutex_;  // a listener-delivery node writes on Cyclone's threads
  std::optional<std::uint32_t> episode_;
  std::chrono::steady_clock::time_point kept_{};
};

// The sampling period: a tenth of the smallest runtime.frame_stall_timeout_s (0.1 s), so the
// coordinator's stall clock lags the newest frame by less than a tenth of its timeout; 100
// frames a second for a viewer.
inline constexpr std::chrono::milliseconds kFrameSamplePeriod{10};

class FrameWriter {
 public:
  explicit FrameWriter(const NodeContext& ctx,
                       std::chrono::nanoseconds period = kFrameSamplePeriod);

  // On brids/frame, then on brids/frame_sampled if FrameSampling keeps it.
  void Write(const wire::Frame& f);
  // Before the first frame of a run: 'path' readers of brids/frame (the agents; plus
  // runtime.observers) and 'sampled' of brids/frame_sampled (the coordinator), as
  // NodeContext::AwaitReaders.
  bool AwaitReaders(std::uint32_t path, std::uint32_t sampled) const;
  // Whether the writes never wait (StepDelivery: a listener-delivery node must not block).
  [[nodiscard]] bool NeverThrottles() const;
  [[nodiscard]] const Writer<wire::Frame>& every() const { return every_; }
  [[nodiscard]] const Writer<wire::Frame>& sampled() const { return sampled_; }

 private:
  const NodeContext& ctx_;
  Writer<wire::Frame> every_;
  Writer<wire::Frame> sampled_;
  FrameSampling sampling_;
};

}  // namespace brids::dds
