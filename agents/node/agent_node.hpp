// The agent node: one learner as its own DDS participant (docs/DESIGN.md). It has no branch on
// which backend (simulator, or bridge + tracker) writes the poses and frames. Its episode cycle
// (which START, ABORT or frame it acts on, in which phase) is AgentPhaseMachine
// (agent_phase.hpp, its transition table); a process hosts one or several (agent_host.hpp).
//
// On brids/episode START n it adopts its merged table of episode n-1 (when that episode
// shared), then begins episode n.
// LOCKSTEP (runtime.mode): on each brids/frame k of the current episode it waits for frame
// k's poses of its robot and the insect, then either acts (brids/action for frame k) or, on
// the final frame, learns the last step and publishes brids/episode_stats and brids/qtable.
// REAL_TIME: every runtime.decision_period_s of its clock it decides on the latest poses of
// the episode (the learner scores the previous decision's action on the insect's move since,
// as per frame in lockstep); the final frame (terminated/truncated) ends the episode as in
// lockstep. Either mode: brids/episode ABORT n discards the attempt — the table goes back to
// what it was when episode n began, nothing is published — and START n may follow again.
// It calls exactly the library code the in-process runner calls.
// Delivery (LOCKSTEP, runtime.delivery): WAITSET, its main thread wakes on each brids/frame
// and acts; LISTENER, it decides and writes its action inside brids/frame's
// on_data_available, on Cyclone's receive thread, and hands to its main thread only what may
// wait (the run's first action, the final frame, a frame it cannot act on); it logs
// per episode how many actions it decided there (dds::StepDelivery). Its actions go on the
// process's one brids/action writer (ActionBatch, action_batch.hpp: the actions of a frame that
// the process's learners decide in the listener leave together); its statistics and table on
// writers of its own participant (labelled dds::AgentLabel(id)).
//
// Evaluation mode (learning.evaluation.policy_file or --policy FILE): the saved table is
// loaded at start (a missing, corrupt or mis-shaped file: exit 2 naming it) and the learner
// acts greedily (no exploration, no learning); merged tables are ignored. Statistics and the
// (unchanged) table are still published, so the coordinator's episode cycle is the same.
// Training: whenever its table takes its end-of-episode value (its merged table, or its own
// when the episode does not share) the agent writes it to run.out_dir/policy_agent<N>.pb,
// atomically: that file is also its checkpoint.
// Crashes (LOCKSTEP): a process that finds an episode already past frame 0 when it starts
// (an agent restarted after a crash) sits that episode out and joins at the next START; so
// does one that began an episode whose frames it never gets (it came up as it ended). If
// that START is past episode 1 and its checkpoint belongs to this run (policy_file SameRun)
// and to an earlier episode, it resumes from it — its table as of its last completed
// episode — and publishes that table on brids/qtable under the checkpoint's episode.
// Out of view (REAL_TIME): a frame of the episode that comes while this robot's or the
// insect's newest pose of the episode is older than runtime.pose_stale_s (none yet counts
// from the episode's begin) is not acted on and is counted unobserved; the agent says so once
// per outage, and when the final frame comes it still ends the episode — with no pose of the
// episode at all it learns nothing — and publishes its statistics (unobserved_frames and the
// remark, wire::EpisodeStats) and table. When the coordinator records it absent from an
// episode (brids/episode_record absent_agent_ids) it keeps its own table for the next one.
// The simulator lost (LOCKSTEP): with no frames the agent does not act; when a writer of the
// frames it received loses liveliness it says so once, and once more when frames come again.
// The coordinator then aborts the episode (the ABORT above: the learner back to the episode's
// start, the attempt's poses and frames dropped) and starts it again.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <set>

#include "agents/learning/learner.hpp"
#include "agents/node/action_batch.hpp"
#include "agents/node/agent_phase.hpp"
#include "agents/node/observation_tally.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/step_delivery.hpp"
#include "idl/dds/topics.hpp"
#include "idl/dds/writer_liveness.hpp"

namespace brids::agents {

class AgentNode {
 public:
  // 'agent_id' in 1..episode.agents (AgentHost checks it); 'policy' a saved table to act on
  // greedily ("" = learning.evaluation.policy_file, if any); 'actions' the process's one
  // brids/action writer (AgentHost's, shared by its learners; it outlives this node).
  AgentNode(dds::NodeContext& ctx, std::int32_t agent_id, const std::string& policy,
            ActionBatch& actions);
  AgentNode(const AgentNode&) = delete;
  AgentNode& operator=(const AgentNode&) = delete;
  ~AgentNode();
  int Run();
  // Where its table goes at an episode's end instead of brids/qtable (AgentHost with
  // sharing.partial_sums: the host sends one sum of its learners' tables). Set before Run; called
  // on Run's thread.
  using TableSink =
      std::function<void(std::int32_t agent_id, std::uint32_t episode, const QTable& table)>;
  void SetTableSink(TableSink sink) { table_sink_ = std::move(sink); }

 private:
  void HandleControl();
  void HandleMerged();
  // Notes the episodes the coordinator recorded this agent absent from (and why).
  void HandleRecords();
  // Adopts the merged table of the finished episode once it is in (training only).
  void AdoptMerged();
  // Logs (once per writer) another process publishing statistics under this agent's id;
  // true when that process was first (past episode 0, or announced earlier): this one stops.
  bool CheckDuplicateId();
  void BeginPending();
  // Lockstep: tries to handle the pending frame; false while its poses have not all arrived.
  bool HandleFrame(const wire::Frame& f);
  // Real time: the final frame ends the episode; a decision is due every decision period.
  void RealTimeStep();
  // Real time: true while this robot's or the insect's newest pose is older than
  // runtime.pose_stale_s (the simulator or tracker is gone); says so once per outage.
  bool PosesStale(dds::Clock::time_point now);
  // What has no fresh pose at 'now' ("robot 3", "the insect", both), "" when both are fresh.
  [[nodiscard]] std::string Unobserved(dds::Clock::time_point now) const;
  // Notes the writer of every frame taken; logs (once) a frame writer losing liveliness and
  // (once) frames coming again from a new one.
  void TrackFrameWriters(const std::vector<dds::Sample<wire::Frame>>& frames);
  // ABORT: forgets the aborted attempt's poses and frames.
  void DropAttempt();
  void Decide(const Observation& obs, std::uint32_t frame);
  // 'obs' nullopt: no pose of the robot or the insect in the whole episode (nothing learned).
  void FinishEpisode(const std::optional<Observation>& obs, bool terminated, std::uint32_t frame);
  // Takes the frames that came and handles the newest as the mode wants: the step that
  // runtime.delivery LISTENER runs in brids/frame's on_data_available (dds::StepDelivery).
  void FrameStep();
  // Lockstep: what the pending frame calls for in this phase (AgentPhaseMachine::Frame). On the
  // receive thread (LISTENER) only what cannot wait: the run's first action (it waits for its
  // readers), the final frame (it writes the checkpoint) and a frame without this robot's or
  // the insect's pose (it stays pending until written again) are handed to the main thread.
  void LockstepFrame();
  void SavePolicyFile();
  // Tells actions_ which lockstep episode this learner runs now (after every step).
  void ReportOwed();
  // At this process's first episode, past episode 1: the table from its checkpoint.
  void ResumeFromCheckpoint(std::uint32_t episode);
  // Takes the poses a frame carries (wire schema 9: Frame.poses) and keeps the newest of this
  // robot and of the insect (and, with the teammate state, of the other robots). A frame whose
  // poses do not match it (their count, episode, frame, one per entity) is rejected whole;
  // a bad pose alone is rejected and the rest kept. Both are logged with the writer and
  // counted. False when the frame was rejected.
  bool TakePoses(const dds::Sample<wire::Frame>& frame);
  // Poses of this robot and the insect in 'episode' (at 'frame', or the latest of any frame);
  // 'frame_out' gets the robot pose's frame.
  std::optional<Observation> ObservationAt(std::uint32_t episode,
                                           std::optional<std::uint32_t> frame,
                                           std::uint32_t* frame_out = nullptr);

  dds::NodeContext& ctx_;
  std::int32_t id_;
  bool real_time_;
  Learner learner_;
  bool evaluating_ = false;
  std::string policy_out_;  // "" = do not write
  Vec2 goal_;
  dds::Reader<wire::EpisodeControl> control_;
  dds::Reader<wire::Frame> frames_;
  dds::Reader<wire::MergedQTable> merged_;
  dds::Reader<wire::EpisodeRecord> records_;
  ActionBatch& actions_;  // the process's brids/action writer (action_batch.hpp)
  dds::Writer<wire::EpisodeStats> stats_;
  dds::Writer<wire::QTable> tables_;
  dds::Reader<wire::EpisodeStats> all_stats_;  // every agent's: duplicate-id detection
  dds::WaitSet waitset_;
  dds::StepDelivery delivery_;  // runtime.delivery (lockstep): where FrameStep runs
  std::uint64_t decided_ = 0, decided_in_listener_ = 0;  // actions of the current episode

  // The episode cycle: the current episode, its phase, the frames acted on (agent_phase.hpp).
  AgentPhaseMachine phase_;
  std::optional<wire::EpisodeControl> start_;  // a START not yet begun
  std::optional<wire::MergedQTable> merged_table_;
  std::optional<wire::Frame> pending_frame_;
  std::optional<wire::Pose> robot_pose_, insect_pose_;  // newest valid ones taken (TakePoses)
  // The other robots' newest poses by id, kept only with the state's teammate dimension
  // (learning.state.teammate_bearings > 0); an observation holds those of the robot's frame.
  bool wants_teammates_ = false;
  std::map<std::int32_t, wire::Pose> teammates_;
  // When robot_pose_ / insect_pose_ last moved on to a newer frame (real time).
  dds::Clock::time_point robot_seen_{}, insect_seen_{};
  std::optional<dds::Clock::time_point> stale_since_;  // poses too old: not acting since
  std::uint64_t outages_ = 0;
  dds::Clock::time_point began_at_{};  // when this process began the current episode
  ObservationTally tally_;
  std::map<std::uint32_t, std::string> recorded_absent_;  // episode -> the coordinator's reason
  dds::WriterLiveness frame_writers_;  // of frames_: those that wrote frames, and if alive
  std::optional<dds::Clock::time_point> frames_lost_since_;  // a frame writer lost since
  std::optional<wire::Action> last_action_;  // written again if its frame is published again
  dds::Deadline next_decision_{};
  std::uint64_t rejected_ = 0;
  std::set<dds_instance_handle_t> duplicates_;
  std::set<dds_instance_handle_t> foreign_stats_;  // unlabelled writers of id_'s statistics
  // Later processes with this id, answered (CheckDuplicateId), by when this one last answered:
  // answered again every second while their writer is alive, so one answer lost to them (a
  // keep-last reader, historical data still being fetched) does not leave both running.
  std::map<dds_instance_handle_t, dds::Clock::time_point> answered_;
  dds::WriterLiveness stats_writers_;  // of all_stats_: which writers are agent id_'s own
  std::int64_t hello_ns_ = 0;          // when this process announced its id
  std::optional<wire::EpisodeStats> last_stats_;  // the last statistics written
  TableSink table_sink_;                          // empty: the table goes on brids/qtable
};

}  // namespace brids::agents
