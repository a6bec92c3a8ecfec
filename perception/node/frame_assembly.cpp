#include "perception/node/frame_assembly.hpp"

namespace brids::perception {

void FrameAssembly::AddPose(const wire::Pose& pose) {
  poses_[{pose.episode, pose.frame}][pose.entity_id] = pose;
  Trim(poses_);
}

void FrameAssembly::AddRefused(std::uint32_t episode, std::uint32_t frame) {
  ++refused_[{episode, frame}];
  Trim(refused_);
}

void FrameAssembly::AddMarker(const wire::Frame& marker) {
  markers_[{marker.episode, marker.number}] = marker.entity_count;
  marked_source_ = true;
  Trim(markers_);
}

std::optional<FrameAssembly::Key> FrameAssembly::Newest(std::size_t expected) const {
  for (auto it = poses_.rbegin(); it != poses_.rend(); ++it) {
    if (it->second.empty()) continue;
    if (const auto m = markers_.find(it->first); m != markers_.end()) {
      const auto r = refused_.find(it->first);
      const std::size_t arrived = it->second.size() + (r == refused_.end() ? 0 : r->second);
      if (arrived >= m->second) return it->first;
      continue;
    }
    // Unmarked frame of a source that marks its frames: its marker (and maybe poses) are still
    // on their way.
    if (marked_source_) continue;
    if (it->second.size() >= expected || it != poses_.rbegin()) return it->first;
  }
  return std::nullopt;
}

const FrameAssembly::Poses& FrameAssembly::PosesOf(const Key& frame) const {
  static const Poses kNone;
  const auto it = poses_.find(frame);
  return it == poses_.end() ? kNone : it->second;
}

}  // namespace brids::perception
