// The frames a viewer draws, assembled from brids/pose and brids/frame samples as they arrive
// (no DDS entities). DDS orders samples per writer only: a pose repaired after a loss can
// arrive after newer poses and after its frame's marker, so a frame is drawn only once it is
// whole, never with an entity left where an older frame had it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>

#include "idl/dds/messages.hpp"

namespace brids::perception {

class FrameAssembly {
 public:
  using Key = std::pair<std::uint32_t, std::uint32_t>;  // (episode, frame)
  using Poses = std::map<std::int32_t, wire::Pose>;     // by entity id

  // The last 'keep' frames are held; older ones are dropped as newer ones arrive.
  explicit FrameAssembly(std::size_t keep = 8) : keep_(keep) {}

  void AddPose(const wire::Pose& pose);
  // A pose of that frame that arrived and was refused (it counts towards the frame's marker).
  void AddRefused(std::uint32_t episode, std::uint32_t frame);
  void AddMarker(const wire::Frame& marker);

  // The newest whole frame: a marked frame once every pose its marker counts has arrived; from
  // a source that never marks its frames, one holding 'expected' entities or followed by a
  // newer frame's poses (lost entities stay missing). nullopt when there is none.
  [[nodiscard]] std::optional<Key> Newest(std::size_t expected) const;
  // The poses of a frame (empty when it is not held).
  [[nodiscard]] const Poses& PosesOf(const Key& frame) const;

 private:
  template <typename Map>
  void Trim(Map& m) const {
    while (m.size() > keep_) m.erase(m.begin());
  }

  std::size_t keep_;
  std::map<Key, Poses> poses_;
  std::map<Key, std::uint32_t> markers_;  // entity count by frame
  std::map<Key, std::uint32_t> refused_;
  bool marked_source_ = false;  // a marker has arrived: the source marks its frames
};

}  // namespace brids::perception
