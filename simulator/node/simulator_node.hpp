// The simulator node: the world as its own DDS participant (lockstep training, DESIGN.md).
//
// On brids/episode START n it resets the world with the episode seed and publishes frame 0
// (every pose on brids/pose, then brids/frame). It steps when every agent of the deployment
// has sent its brids/action for the current frame — all actions of a frame apply together,
// in agent-id order, through the same Simulator::Step the in-process runner calls — and
// publishes the next frame, until the iteration cap (or arrival with end_on_arrival). Actions
// from unknown agents, with an out-of-range index, non-finite targets or for another frame
// are rejected with a logged reason naming the sender and counted, never applied.
//
// Perception in the loop (perception.in_the_loop): the poses go to brids/truth instead and no
// brids/frame is written; the tracker node renders and tracks each truth frame and writes
// brids/pose and brids/frame. The episode then ends on the tracker's final frame (its
// terminated/truncated), so the simulator, the agents and the coordinator agree on it.
#pragma once

#include <optional>
#include <vector>

#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"
#include "simulator/world/episode_tally.hpp"
#include "simulator/world/world.hpp"

namespace brids::sim {

class SimulatorNode {
 public:
  static constexpr std::string_view kKind = "simulator";
  explicit SimulatorNode(dds::NodeContext& ctx);
  int Run();

 private:
  void StartEpisode(const wire::EpisodeControl& c);
  void PublishFrame();
  void CollectActions();
  bool AllActed() const;
  void StepFrame();
  void CheckTrackerEnd();  // in the loop: the tracker's final frame ends the episode

  dds::NodeContext& ctx_;
  Simulator sim_;
  std::uint32_t agents_;
  std::uint32_t iterations_;
  bool end_on_arrival_;
  std::uint32_t action_count_;  // valid action indices are 0..action_count_-1
  dds::Reader<wire::EpisodeControl> control_;
  dds::Reader<wire::Action> actions_;
  bool in_the_loop_;
  dds::Writer<wire::Pose> poses_;                 // brids/pose, or brids/truth in the loop
  std::optional<dds::Writer<wire::Frame>> frames_;  // not in the loop
  std::optional<dds::Reader<wire::Frame>> tracker_frames_;  // in the loop
  dds::WaitSet waitset_;

  std::uint32_t episode_ = 0;
  bool running_ = false;
  std::uint32_t frame_ = 0;
  EpisodeTally tally_;
  std::vector<RobotCommand> commands_;
  std::vector<bool> acted_;
  std::uint64_t rejected_ = 0;
};

}  // namespace brids::sim
