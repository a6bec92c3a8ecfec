// The coordinator node (docs/DESIGN.md). Its run is one phase type and its transitions
// (CoordinatorPhaseMachine, coordinator/coordinator_phase.hpp: the table of what it does when X
// arrives in phase Y; each transition logged at debug level); Run() does, in each phase, what
// the phase is for. The bookkeeping is the library's: the episode's inputs, deadlines, absent
// agents and record (EpisodeCollection), which process stands for each agent (AgentWriters,
// fed from dds::WriterLiveness), the log lines (coordinator_lines.hpp).
//
// It waits until every agent of the deployment is on the bus
// (at most runtime.start_timeout_s: then it exits 1 with one line naming what is missing),
// then for each episode n publishes START n with its seed, waits for the episode's final
// brids/frame (its outcome) and every agent's brids/qtable and brids/episode_stats, scores and
// merges through EpisodeCoordinator (the in-process runner's code), publishes each learner's
// brids/qtable_merged (one shared sample, target wire::kSharedMergeTarget, when the strategy
// gives everyone the same table) and the brids/episode_record. After the last episode it
// writes END, prints the per-episode table, writes the CSV (--out) and exits 0.
//
// Collection (EpisodeCollection, coordinator/episode_collection.hpp): after the final frame
// it waits at most runtime.collect_timeout_s for the agents' statistics and tables; one still
// missing then is recorded absent with the reason (EpisodeRecord.absent_reasons) and the run
// goes on. An agent whose statistics say it never observed anything is absent ("no
// observation"), not scored or merged.
// Partial sums (sharing.partial_sums, equal and visit_weighted sharing): a brids_agent process
// hosting several learners sends one brids/qtable_partial for them instead of each table; the
// merge adds them (MergeWithPartials). The rule when a partial's sources and the agents scored
// do not match is EpisodeCollection's: the partial is dropped and its sources without an own
// table are absent, each with the reason.
// LOCKSTEP (runtime.mode): episode n+1 starts as soon as episode n is recorded.
// Only an agent's own writers count for it (labelled dds::AgentLabel, as every writer of the
// agent node; dds::WriterLiveness): another writer's statistics or tables for it are ignored.
// Crashes: an agent whose statistics writer is gone (WriterLiveness: liveliness lost, or
// unmatched) during episode n is absent from it: the episode completes with the survivors
// (their scores, and merge weights renormalised over them), the EpisodeRecord names the
// absent agents, and the run goes on. Before each later episode the coordinator waits up to
// runtime.rejoin_wait_s for agents that are down to come back (a restarted process announces
// itself), and START lists the agents taking part (EpisodeControl.agent_ids).
// The simulator lost (LOCKSTEP): when a writer of episode n's frames loses liveliness (or no
// frame writer is alive) before n's final frame, the coordinator logs it, writes ABORT n (the
// agents put their learners back to n's start, the simulator, if one is up, stops), waits for
// a live frame writer (the launcher's restart policy, or a simulator started by hand), drops
// whatever the partial attempt left on the bus and starts n again (same seed, from frame 0).
// With perception in the loop the frames are the tracker's: the simulator's writer of
// brids/truth is watched the same way (a lost tracker is a lost frame writer).
// The record counts the attempts cut off (EpisodeRecord.interrupted_attempts); nothing of
// them is scored, merged or recorded.
// Checkpoint (run.out_dir/coordinator.ckpt, coordinator/checkpoint.hpp): every completed
// episode is appended durably before it is published. A coordinator restarted with the same
// config while the deployment is mid-run (an agent's statistics are past episode 0) resumes
// after the last checkpointed episode: it publishes that episode's merged tables and record
// again and collects the next one (whose outcome and contributions the simulator and agents
// still hold); otherwise it starts a new run and a new checkpoint. In REAL_TIME, when that
// next episode is under way (its frames arrive), it is collected without waiting for the
// operator's START_EPISODE, which was given to the coordinator that died.
//
// A stalled frame writer (alive, so liveliness never fires, but no new brids/frame of episode
// n for runtime.frame_stall_timeout_s while no e-stop is latched on brids/estop; time under an
// e-stop does not count, FrameStallClock): the coordinator logs one line naming the topic and
// the writer, writes ABORT n (every node drops the attempt; the agents put their tables back to
// n's start), records n with every taking-part agent absent for the stall (no one scored or
// merged) and starts n+1. When n+1 then stalls before its first frame, the frame source is gone
// for good: one error line, exit 1 (the checkpoint holds n, so a restart resumes after it).
//
// REAL_TIME: episode n starts on an OperatorCommand START_EPISODE on brids/operator (any
// source: teleop, CLI), or at once with runtime.auto_start. It ends on the frame writer's
// final frame (terminated = arrival, truncated = iteration cap or runtime.episode_timeout_s).
// ABORT_EPISODE while it runs writes brids/episode ABORT n: the attempt is discarded — not
// scored, merged or recorded (the agents put their tables back, as when the thesis's
// operator re-placed the beetle) — and the next START runs episode n again (same seed).
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <set>

#include "agents/node/partial_sum.hpp"
#include "coordinator/agent_writers.hpp"
#include "coordinator/checkpoint.hpp"
#include "coordinator/coordinator.hpp"
#include "coordinator/coordinator_phase.hpp"
#include "coordinator/episode_collection.hpp"
#include "coordinator/frame_stall.hpp"
#include "idl/dds/estop.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"
#include "idl/dds/writer_liveness.hpp"

namespace brids::coordinator {

class CoordinatorNode {
 public:
  static constexpr std::string_view kKind = "coordinator";
  struct Flags {
    std::string out_dir;
    bool json = false;
  };
  static void AddFlags(CLI::App& app, Flags& f);

  CoordinatorNode(dds::NodeContext& ctx, const Flags& flags);
  // Steps the phase machine until the run ends; the exit code (0 ended or stopped, 1 failed).
  int Run();

 private:
  // What each phase does (Run calls the one of the current phase).
  void Deploy();       // kDeploying: WaitForAgents, then ResumeOrStart
  void Start();        // kStarting: the operator's START (REAL_TIME), agents down, START n
  void Collect();      // kRunning, kCollecting: one wake of the collection
  void Interrupted();  // kInterrupted: WaitForSimulator
  int End();           // kEnded: END, the table, episodes.csv

  // Up to runtime.start_timeout_s; true when the deployment is up, false if stopped first or
  // (with one error line naming what is missing) when the deadline passed.
  bool WaitForAgents(bool& timed_out);
  // REAL_TIME: waits for the operator's START (or returns at once with auto_start); false
  // if stopped first.
  bool WaitForOperatorStart(std::uint32_t episode);
  // REAL_TIME, resumed from the checkpoint: true when frames of 'episode' (not its final one)
  // arrive within 2 s — it is under way (the operator started it before this process did), so
  // it is collected without waiting for another START_EPISODE.
  bool UnderWay(std::uint32_t episode);
  // True for a sample of 'episode'; a later one is rejected (logged, counted), an earlier one
  // (past episode 0, the agents' announcements) logged as stale; neither is used.
  bool OfEpisode(const char* what, std::int32_t agent, std::uint32_t of, std::uint32_t episode);
  // LOCKSTEP, before the episode's final frame: true when a writer of its frames lost
  // liveliness or no frame writer is alive (the simulator is gone) — with perception in the
  // loop likewise for its truth (the frames are the tracker's). 'node' and 'writer' name it.
  bool SimulatorGone(std::string& node, std::string& writer);
  // The live writers of this episode's frames, for a log line: "writer (the simulator or
  // tracker, publication 0x1a2b)".
  std::string FrameWriters();
  // After an interrupted attempt: waits for a live frame writer (and truth writer, in the
  // loop), dropping what arrives meanwhile (the partial attempt's frames and contributions);
  // false if stopped first or none came within runtime.start_timeout_s (one error line).
  bool WaitForSimulator(std::uint32_t episode);
  // START lists 'taking_part' (EpisodeControl.agent_ids); ABORT and END list no one.
  // Each waits (1 s at most) for the acknowledgement of the control written before it.
  void WriteControl(std::uint32_t episode, wire::EpisodePhase phase,
                    const std::vector<std::uint32_t>& taking_part = {});
  void AwaitControlAcks();
  void Publish(const EpisodeRecord& r, const std::vector<MergedTable>& merged);
  // Scores and merges the collected episode, checkpoints and publishes its record.
  void RecordEpisode();
  // Resumes from the checkpoint when it belongs to this run and the deployment is mid-run
  // (else starts a new checkpoint); returns the first episode to run.
  std::uint32_t ResumeOrStart();
  // Takes the hosts' partial sums of this episode into the collection (checked; a bad one is
  // rejected, logged and counted; one from a writer not labelled agents::PartialSumLabel of its
  // sources is ignored as foreign).
  void TakePartials(EpisodeCollection& c);
  // Learns which of the agents' own statistics writers are alive (stats_writers_) and feeds
  // AgentWriters (announced, lost: "agent N is gone" once), and returns 'samples' without
  // those of writers that are not the agent's own (logged, counted).
  std::vector<dds::Sample<wire::EpisodeStats>> OwnStats(
      std::vector<dds::Sample<wire::EpisodeStats>> samples);
  // A sample of 'agent' from a writer that is not its own: never used; logged once per writer.
  void Foreign(const char* what, std::int32_t agent, dds_instance_handle_t publication);
  // Episode n > 1: waits up to runtime.rejoin_wait_s for agents that are down; the agents
  // taking part in episode n.
  std::vector<std::uint32_t> AgentsFor(std::uint32_t episode);

  static constexpr std::int32_t kContributionDepth = 4;  // per agent, statistics and tables

  dds::NodeContext& ctx_;
  Flags flags_;
  std::string out_dir_;
  EpisodeCoordinator coordinator_;
  std::uint32_t agents_;
  std::uint32_t states_;
  std::uint32_t actions_;
  dds::Writer<wire::EpisodeControl> control_;
  std::optional<std::uint32_t> unacked_control_;  // the episode of the last control written
  dds::Writer<wire::MergedQTable> merged_;
  dds::Writer<wire::EpisodeRecord> records_;
  // brids/frame_sampled (idl/dds/frame_writer.hpp): an episode's first and final frames and
  // about one a tenth of the stall timeout (at most 10 ms) of the rest; the coordinator is off
  // the frame's path and reads no brids/frame.
  dds::Reader<wire::Frame> frames_;
  std::optional<dds::Reader<wire::Pose>> truth_;  // LOCKSTEP with perception in the loop
  dds::Reader<wire::EpisodeStats> stats_;
  dds::Reader<wire::QTable> tables_;
  // sharing.partial_sums with equal or visit_weighted sharing: hosts' partial sums.
  std::optional<agents::PartialKind> partial_kind_;
  std::optional<dds::Reader<wire::PartialQTable>> partials_;
  dds::LiveWriters partial_writers_;  // a partial counts from a writer labelled for its sources
  bool real_time_;  // runtime.mode REAL_TIME: the operator starts and aborts episodes
  // brids/estop (the stall clock does not run while it is latched) and brids/operator (the
  // operator's START and ABORT in REAL_TIME, and CLEAR_ESTOP).
  dds::EStopWatch estop_;
  dds::WaitSet waitset_;

  CoordinatorPhaseMachine phase_;
  // The episode being collected; its taking-part agents are the START's (one list).
  std::optional<EpisodeCollection> collection_;
  std::chrono::steady_clock::time_point last_log_{};  // of the periodic "waiting" line
  std::chrono::steady_clock::time_point run_start_{};
  std::vector<EpisodeRecord> records_done_;
  std::vector<MergedTable> last_merged_;
  std::filesystem::path checkpoint_file_;  // "" = no checkpoint (no out dir)
  RunIdentity run_;
  // Each agent's own writers of statistics and tables (labelled dds::AgentLabel, as every
  // writer of the agent node) and their liveness: only those count for an agent, so another
  // participant writing agent-shaped samples neither stands in for a missing agent nor, when
  // it leaves, makes a live one gone. Which of an agent's writers stands for it: agent_writers_.
  dds::WriterLiveness stats_writers_;
  dds::WriterLiveness table_writers_;
  AgentWriters agent_writers_;
  std::set<dds_instance_handle_t> foreign_writers_;  // each logged once
  // The writers of a topic the episode needs: those alive when it started (the START's wait
  // for acknowledgements may outlast a dead writer's samples in a depth-1 reader) and those
  // that wrote samples of it; and whether one of them, or every writer, is gone.
  struct WorldWriters {
    dds::LiveWriters live;
    std::set<dds_instance_handle_t> seen;
    template <typename R>
    void Start(const R& reader) {
      live.Update(reader);
      seen = live.alive();
    }
    template <typename R>
    bool Gone(const R& reader) {
      return !AnyAlive(reader) ||
             std::any_of(seen.begin(), seen.end(), [&](auto h) { return !live.Alive(h); });
    }
    template <typename R>
    bool AnyAlive(const R& reader) {
      live.Update(reader);
      return live.alive_count() > 0;
    }
  };
  WorldWriters frame_writers_;
  WorldWriters truth_writers_;
  std::uint32_t last_frame_ = 0;  // the newest frame number of it seen
  std::uint64_t rejected_ = 0;
};

}  // namespace brids::coordinator
