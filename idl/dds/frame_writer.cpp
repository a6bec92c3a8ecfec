#include "idl/dds/frame_writer.hpp"

#include "idl/dds/topics.hpp"

namespace brids::dds {

bool FrameSampling::Keep(std::uint32_t episode, bool final,
                         std::chrono::steady_clock::time_point now) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const bool keep = final || episode_ != episode || now - kept_ >= period_;
  if (keep) {
    episode_ = episode;
    kept_ = now;
  }
  return keep;
}

FrameWriter::FrameWriter(const NodeContext& ctx, std::chrono::nanoseconds period)
    : ctx_(ctx),
      every_(ctx.MakeWriter(kFrameTopic)),
      sampled_(ctx.MakeWriter(kFrameSampledTopic)),
      sampling_(period) {}

void FrameWriter::Write(const wire::Frame& f) {
  every_.Write(f);
  if (sampling_.Keep(f.episode, f.terminated || f.truncated, std::chrono::steady_clock::now())) {
    sampled_.Write(f);
  }
}

bool FrameWriter::AwaitReaders(std::uint32_t path, std::uint32_t sampled) const {
  const bool all = ctx_.AwaitReaders(every_, path);
  return ctx_.AwaitReaders(sampled_, sampled, false) && all;
}

bool FrameWriter::NeverThrottles() const {
  return every_.NeverThrottles() && sampled_.NeverThrottles();
}

}  // namespace brids::dds
