// Which frames of an episode an agent had no fresh observation for (REAL_TIME: no pose of its
// robot or of the insect newer than runtime.pose_stale_s, so it did not act), and the remark
// its statistics carry (wire::EpisodeStats.unobserved_frames and remark). Plain library: no
// DDS, no clock.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace brids::agents {

class ObservationTally {
 public:
  // A new episode: nothing counted.
  void Begin(std::uint32_t episode);
  // Frame 'frame' of the episode came; 'missing' names what had no fresh pose ("robot 3",
  // "the insect", "robot 3 and the insect"), "" when the agent could act on it. A frame
  // number is counted once (a frame written again is the same frame).
  void Frame(std::uint32_t frame, const std::string& missing);

  [[nodiscard]] std::uint32_t frames() const { return frames_; }
  [[nodiscard]] std::uint32_t unobserved() const { return unobserved_; }
  // "" when every frame was observed, else e.g. "no fresh pose of robot 3 on 38 of 50 frames
  // of episode 2 (the first at frame 12)".
  [[nodiscard]] std::string Remark() const;

 private:
  std::uint32_t episode_ = 0;
  std::optional<std::uint32_t> last_frame_;
  std::uint32_t frames_ = 0;
  std::uint32_t unobserved_ = 0;
  std::optional<std::uint32_t> first_unobserved_;
  std::vector<std::string> missing_;  // what was missing, in the order first seen
};

}  // namespace brids::agents
