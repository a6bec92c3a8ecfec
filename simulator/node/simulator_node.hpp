// The simulator node: the world as its own DDS participant (docs/DESIGN.md). Its episode cycle
// (idle, running, paused, ended, aborted, and what each input does in each) is
// SimulatorPhaseMachine (simulator_phase.hpp, its transition table).
//
// LOCKSTEP (runtime.mode, default; training): on brids/episode START n it resets the world
// with the episode seed and publishes frame 0 (every pose on brids/pose, then brids/frame).
// It steps when every agent of the deployment has sent its brids/action for the current
// frame — all actions of a frame apply together, in agent-id order, through the same
// Simulator::Step the in-process runner calls — and publishes the next frame, until the
// iteration cap (or arrival with end_on_arrival).
//
// Delivery (LOCKSTEP, runtime.delivery): WAITSET, its main thread wakes on each brids/action;
// LISTENER, it takes the actions, steps the world and writes the next frame inside
// brids/action's on_data_available, on Cyclone's receive thread, once the last action of the
// frame is in (its pose and frame writers keep last: a write there never waits); control,
// repeated frames and liveness stay on its main thread; it logs per episode how many frames it
// stepped there (dds::StepDelivery).
//
// REAL_TIME (free run, for real-time runs, teleop and the formation demo): the same world
// steps every runtime.frame_period_s of its own (steady) clock, with frame_period_s as the
// simulated time of a step (so robots move at their real wheel-speed limit), applying the
// LAST action received per robot; a robot with no action in this episode holds still. An
// action's target is where the robot drives (action_index -1 = an explicit target only, e.g.
// teleop or formation); actions of the current episode or of episode 0 (not tied to an
// episode) are applied, older ones dropped. Each step publishes the poses, then the Frame.
// The frame writer decides the end: terminated = arrival (episode.end_on_arrival),
// truncated = the iteration cap or runtime.episode_timeout_s on its clock.
// Episodes: brids/episode START n from the coordinator (it always takes over); ABORT n stops
// episode n at once (no final frame; the coordinator discards it). Without a coordinator on
// the bus (no writer of brids/episode matched) the simulator starts its own next episode on
// an OperatorCommand START_EPISODE on brids/operator from any source (or at once with
// runtime.auto_start) and stops it on ABORT_EPISODE; its seed is EpisodeSeed(run.seed, n).
//
// Crashes (LOCKSTEP): an episode's START lists the agents taking part (EpisodeControl
// .agent_ids; empty = all). The simulator waits only for those, and stops waiting for one
// whose own action writer is gone (WriterLiveness: liveliness lost, or unmatched): it logs it, its
// robot holds still, and the lockstep goes on with the survivors; likewise for one that dies
// before its first action (its writer is known by its label, dds::AgentsLabel; one not on the
// bus yet, a late joiner, is waited for). An agent the coordinator lists again (restarted) takes
// part from that episode's frame 0. While idle after an episode it writes the final frame again
// every second, so a coordinator that restarted gets the outcome. A simulator restarted mid-episode
// takes the newest brids/episode sample: the coordinator's ABORT of the interrupted episode
// (nothing to do), then its START again, run from frame 0.
//
// E-stop (dds::EStopWatch, as the bridge keeps it): while brids/estop is engaged, every
// simulated robot holds still whatever its actions say, until an operator CLEAR_ESTOP; the
// beetle walks on and the frames go on (a real robot stopped by the bridge behaves the same).
// World-only: the bridge stops the emulated robots itself.
//
// Bad actions (unknown agents, an out-of-range index, non-finite targets, a frame or episode
// not yet published) are rejected with a logged reason naming the sender and counted, never
// applied.
//
// Foreign writers (LOCKSTEP): only agent n's own brids/action writer — one whose label names n,
// dds::AgentsLabel: the writer of the brids_agent process hosting learner n, labelled
// "agent n" or for all its learners, "agents 1-3" — acts for agent n and counts for its liveness
// (dds::WriterLiveness; that writer dying is all the process's learners gone). The action reader carries a Cyclone filter that refuses every other
// writer's samples for agent n, so a foreign writer (an extra participant in an unsecured
// domain, whatever its ownership strength) never takes agent n's instance: it cannot stall the
// lockstep, and its leaving changes nobody's liveness. Its samples are logged (once per writer,
// then every 100th) and counted, never applied. REAL_TIME keeps DDS exclusive ownership as the
// arbiter (teleop's operator, strength 100, overrides a learner): there a stronger foreign
// writer still takes a robot over; a secured domain (deploy/security) is what keeps it out.
//
// Perception in the loop (perception.in_the_loop): the poses go to brids/truth instead and no
// brids/frame is written; the tracker node renders and tracks each truth frame and writes
// brids/pose and brids/frame. The episode then ends on the tracker's final frame (its
// terminated/truncated), so the simulator, the agents and the coordinator agree on it.
//
// World-only (--world-only, REAL_TIME only; the "emulated real" deployment): the robots are
// not simulated. Each robot's pose is the latest its brids_epuck_emulator wrote on
// brids/robot_truth (the bridge drives the emulators from brids/action); the simulator only
// steps the beetle (its insect model, odor from the actions' pumps, walls and contacts with
// the robots where they are) and publishes every frame as usual — on brids/truth with
// perception in the loop, so the tracker renders and tracks it, else on brids/pose. It starts
// once every robot 1..episode.agents has reported a pose. An emulated pose that is non-finite,
// outside the arena or of an unknown robot is rejected with a log line naming the robot,
// counted, never applied (the robot keeps its last good pose).
#pragma once

#include <chrono>
#include <optional>
#include <set>
#include <vector>

#include "idl/dds/estop.hpp"
#include "idl/dds/frame_writer.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/step_delivery.hpp"
#include "idl/dds/topics.hpp"
#include "idl/dds/writer_liveness.hpp"
#include "simulator/node/simulator_phase.hpp"
#include "simulator/world/episode_tally.hpp"
#include "simulator/world/world.hpp"

namespace brids::sim {

class SimulatorNode {
 public:
  static constexpr std::string_view kKind = "simulator";
  // A frame's N+1 poses leave as one packet per reader (a queued writer, PublishFrame flushes
  // it), then the Frame (sent at once, as every other writer's sample): unbatched, each pose was
  // its own send and wake-up of every reader.
  static constexpr bool kBatchWrites = true;
  static constexpr std::string_view kExamples =
      "brids_simulator --config deploy/config/sim_local.pbtxt\n"
      "brids_simulator --config deploy/config/emulated_real.pbtxt --world-only\n";
  struct Flags {
    bool world_only = false;  // robots' poses from brids/robot_truth (emulators)
  };
  static void AddFlags(CLI::App& app, Flags& flags);
  // Throws config::ConfigError for --world-only outside REAL_TIME.
  SimulatorNode(dds::NodeContext& ctx, const Flags& flags);
  SimulatorNode(const SimulatorNode&) = delete;
  SimulatorNode& operator=(const SimulatorNode&) = delete;
  ~SimulatorNode();
  int Run();

 private:
  int RunLockstep();
  int RunFree();
  // brids/episode: START (begins an episode), ABORT (stops it). True if an episode started.
  bool HandleControl();
  // brids/operator (taken by the e-stop watch), only when no coordinator is on the bus (free
  // run). True if an episode started.
  bool HandleOperator(const std::vector<wire::OperatorCommand>& commands);
  // 'start_stamp_ns': the START's stamp (0 for an episode of its own); a simulator started
  // after it (restarted mid-episode) times runtime.episode_timeout_s from it (EpisodeStartS).
  void StartEpisode(std::uint32_t episode, std::uint64_t seed, bool own,
                    const std::vector<std::int32_t>& agent_ids = {},
                    std::int64_t start_stamp_ns = 0);
  // Stops the current episode for 'why' ("brids/episode ABORT"), if it runs.
  void StopEpisode(const std::string& why);
  void WaitForAgentReaders();
  void PublishFrame();
  void CollectActions();
  // Why the content of 'a' is unusable ("" if it is not): agent id, action index, target.
  [[nodiscard]] std::string ActionProblem(const wire::Action& a) const;
  // Lockstep: the samples the filter refused (not from the agent's own writer): logged and
  // counted; an own writer refused only because it was not known yet gets the frame again.
  void ScreenRefused();
  // Lockstep, before the run's first frame: waits (10 s at most) until every agent has an own
  // action writer (any other writer of brids/action does not count).
  void AwaitOwnActionWriters();
  // LOCKSTEP: marks agents whose action writer is gone as out of this episode.
  void CheckGone();
  // Agent i's brids/action writers, known by their label whether or not it acted.
  [[nodiscard]] std::vector<dds_instance_handle_t> WritersOf(std::size_t i) const;
  // Agent i has not acted in this process, and its writers are all dead (not counting those
  // already dead when the episode started); false while none is known (a late joiner).
  [[nodiscard]] bool DiedBeforeActing(std::size_t i) const;
  bool AllActed() const;
  // Lockstep: takes the actions that came and steps the frame once every taking-part agent
  // has acted: the step that runtime.delivery LISTENER runs in brids/action's
  // on_data_available (dds::StepDelivery).
  void ActionStep();
  void StepFrame();
  void CheckTrackerEnd();  // in the loop: the tracker's final frame ends the episode
  // World-only: takes the emulators' poses (rejecting bad ones), applies the latest to the world.
  void TakeRobotTruth();
  void ApplyRobotTruth();
  // World-only: waits until every robot has reported a pose (or a stop). False on a stop.
  bool AwaitRobotTruth();

  dds::NodeContext& ctx_;
  bool real_time_;
  Simulator sim_;
  std::uint32_t agents_;
  std::uint32_t iterations_;
  std::uint32_t action_count_;  // valid action indices are 0..action_count_-1
  dds::Reader<wire::EpisodeControl> control_;
  // Each agent's own brids/action writers (labelled dds::AgentsLabel) and their liveness; in
  // lockstep also the filter of actions_ (declared first: the reader points at them).
  dds::WriterLiveness live_actions_;
  dds_topic_filter action_filter_;
  dds::Reader<wire::Action> actions_;
  bool in_the_loop_;
  dds::Writer<wire::Pose> poses_;                   // brids/pose, or brids/truth in the loop
  std::optional<dds::FrameWriter> frames_;  // brids/frame and brids/frame_sampled; not in the loop
  std::optional<dds::Reader<wire::Frame>> tracker_frames_;  // in the loop
  bool world_only_;
  std::optional<dds::Reader<wire::Pose>> robot_truth_;  // world-only
  std::vector<std::optional<Pose2>> emulated_;          // world-only: each robot's last good pose
  std::uint64_t rejected_truth_ = 0;
  dds::EStopWatch estop_;  // brids/estop and brids/operator
  dds::WaitSet waitset_;
  dds::StepDelivery delivery_;  // runtime.delivery (lockstep): where ActionStep runs

  // The episode cycle: the current episode and its phase (simulator_phase.hpp).
  SimulatorPhaseMachine phase_;
  // Lockstep: when a frame was last stepped and last published (the main thread's timers).
  std::chrono::steady_clock::time_point last_progress_{}, last_publish_{};
  std::uint64_t stepped_ = 0, stepped_in_listener_ = 0;  // frames of the current episode
  bool awaited_readers_ = false;                 // the run's first frame waited for its readers
  std::int64_t started_ns_ = dds::StampNowNs();  // this process's start (wall clock)
  std::uint32_t frame_ = 0;
  EpisodeTally tally_;
  std::vector<RobotCommand> commands_;
  std::vector<bool> acted_;
  std::vector<bool> has_action_;   // the robot has an action of this episode (real time)
  std::vector<bool> taking_part_;  // listed in this episode's START
  std::vector<bool> gone_;         // taking part, but its writer died during the episode
  std::vector<dds_instance_handle_t> action_writer_;  // of each agent's last valid action
  std::uint64_t foreign_ = 0;                         // actions refused: not the agent's writer
  std::set<dds_instance_handle_t> foreign_writers_;   // each logged once
  std::vector<std::set<dds_instance_handle_t>> dead_at_start_;  // of WritersOf(i), per agent
  std::optional<wire::Frame> final_frame_;  // the last episode's, written again while idle
  std::uint64_t rejected_ = 0;
};

}  // namespace brids::sim
