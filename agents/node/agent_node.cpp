#include "agents/node/agent_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "agents/node/learning_wire.hpp"
#include "agents/node/policy_file.hpp"
#include "idl/dds/frame_poses.hpp"
#include "idl/dds/sample_checks.hpp"

namespace brids::agents {

using namespace std::chrono_literals;

namespace {
std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}
double SecondsOf(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }
// The saved table to act on greedily: --policy, else learning.evaluation.policy_file ("": none).
std::string PolicyOf(const dds::NodeContext& ctx, std::int32_t id, const std::string& flag) {
  return !flag.empty() ? flag
                       : PolicyPathFor(ctx.config().learning().evaluation().policy_file(), id);
}
}  // namespace

AgentNode::AgentNode(dds::NodeContext& ctx, std::int32_t agent_id, const std::string& policy_flag,
                     ActionBatch& actions)
    : ctx_(ctx),
      id_(agent_id),
      real_time_(ctx.config().runtime().mode() == config::Runtime::REAL_TIME),
      learner_(ctx.loaded_config(), static_cast<std::uint32_t>(id_)),
      evaluating_(!PolicyOf(ctx, agent_id, policy_flag).empty()),
      goal_(ctx.config().world().goal().x_mm(), ctx.config().world().goal().y_mm()),
      control_(ctx.MakeReader(dds::kEpisodeTopic)),
      frames_(ctx.MakeReader(dds::kFrameTopic)),
      merged_(ctx.MakeReader(dds::kMergedQTableTopic)),
      records_(ctx.MakeReader(dds::kEpisodeRecordTopic)),
      actions_(actions),
      stats_(ctx.MakeWriter(dds::kEpisodeStatsTopic)),
      tables_(ctx.MakeWriter(dds::kQTableTopic)),
      all_stats_(ctx.MakeReader(dds::kEpisodeStatsTopic)),
      waitset_(ctx.MakeWaitSet()),
      delivery_(ctx, !real_time_ && ctx.config().runtime().delivery() == config::Runtime::LISTENER),
      phase_({.agent_id = agent_id,
              .lockstep = !real_time_,
              .evaluating = evaluating_,
              .share_period = ctx.config().sharing().period_episodes()},
             [this](const std::string& transition) { ctx_.log().debug("{}", transition); }),
      stats_writers_(id_, id_) {
  wants_teammates_ = learner_.states().teammate_bins() > 1;
  waitset_.AttachData(control_);
  if (delivery_.listening()) {
    // The frames come to FrameStep in the listener; what it hands off wakes this guard.
    delivery_.AttachTo(waitset_);  // (ActionBatch checks that its writer keeps last)
  } else {
    waitset_.AttachData(frames_);
  }
  // Not brids/pose: a frame carries its poses (wire schema 9), so the frame is the one sample
  // and the one wake-up per frame. (Reading brids/pose as well cost every frame one more
  // datagram from the simulator and one more receive here; waking on each of the N+1 poses cost
  // every agent N+2 wake-ups a frame: tests/bench/README.md.)
  waitset_.AttachStatus(frames_);  // a frame writer (the simulator) dying wakes it
  waitset_.AttachData(merged_);
  waitset_.AttachData(records_);
  waitset_.AttachData(all_stats_);
  if (evaluating_) {
    const std::string policy = PolicyOf(ctx, id_, policy_flag);
    learner_.mutable_table() =
        LoadPolicy(policy, learner_.states().size(), learner_.actions().size());
    learner_.SetEvaluationMode(true);
    ctx_.log().info("evaluation mode: greedy on {} (no exploration, no learning)", policy);
  } else if (!ctx.config().run().out_dir().empty()) {
    policy_out_ = ctx.config().run().out_dir() + "/policy_agent" + std::to_string(id_) + ".pb";
  }
}

AgentNode::~AgentNode() { delivery_.Stop(); }

bool AgentNode::CheckDuplicateId() {
  bool yield = false;
  auto samples = all_stats_.Take();
  stats_writers_.Update(all_stats_);  // after the take: every sample's writer is matched by now
  for (auto& s : samples) {
    if (!s.info.valid || s.data.agent_id != id_ || s.info.publication == stats_.instance_handle()) {
      continue;
    }
    // Only a process that labels its writers as agent id_ (every brids_agent does) is a
    // duplicate: statistics for id_ from any other participant are not an agent's and never
    // make this one stop.
    if (stats_writers_.KeyOf(s.info.publication) != id_) {
      if (foreign_stats_.insert(s.info.publication).second) {
        ctx_.log().warn(
            "Ignored statistics for agent {} from publication {:#x}, a writer that is not an "
            "agent's own (no agent label).",
            id_, s.info.publication);
      }
      continue;
    }
    // The other process was there first if it is past its announcement (episode > 0, or the
    // answer below: iterations > 0) or announced earlier.
    const bool first = s.data.episode > 0 || s.data.iterations > 0 || hello_ns_ == 0 ||
                       s.info.source_timestamp_ns < hello_ns_;
    if (duplicates_.insert(s.info.publication).second) {
      ++rejected_;
      if (first) {
        ctx_.log().error(
            "duplicate agent id {}: another process (publication {:#x}) also runs as agent {}; "
            "it was first, this process stops [{} rejected]",
            id_, s.info.publication, id_, rejected_);
      } else {
        ctx_.log().error(
            "duplicate agent id {}: another process (publication {:#x}) also runs as agent {}; "
            "it started later and should stop [{} rejected]",
            id_, s.info.publication, id_, rejected_);
      }
    }
    yield |= first;
    // Answer a later one (its announcement may have replaced ours in its keep-last-1 reader).
    if (!first) answered_.emplace(s.info.publication, dds::Clock::time_point{});
  }
  if (yield || answered_.empty()) return yield;
  const auto now = dds::Clock::now();
  for (auto it = answered_.begin(); it != answered_.end();) {
    if (!stats_writers_.Alive(it->first)) {  // it stopped (as it should)
      it = answered_.erase(it);
      continue;
    }
    if (now - it->second >= std::chrono::seconds(1)) {
      wire::EpisodeStats answer;
      answer.agent_id = id_;
      answer.iterations = 1;
      stats_.Write(last_stats_.value_or(answer));
      it->second = now;
    }
    ++it;
  }
  return false;
}

void AgentNode::HandleControl() {
  for (auto& s : control_.Take()) {
    if (!s.info.valid) continue;
    const wire::EpisodeControl& c = s.data;
    const std::uint32_t e = phase_.episode();
    if (c.phase == wire::EpisodePhase::kStart) {
      switch (phase_.Start(c.episode)) {
        case AgentPhaseMachine::OnStart::kIgnore:
          break;
        case AgentPhaseMachine::OnStart::kPendGoneOn:
          // It began e from the START on the bus after its last frame, or it was counted gone.
          ctx_.log().warn(
              "episode {} went on without this agent (START {} is here): it joins there", e,
              c.episode);
          pending_frame_.reset();
          start_ = c;
          break;
        case AgentPhaseMachine::OnStart::kPend:
          start_ = c;
          break;
      }
    } else if (c.phase == wire::EpisodePhase::kAbort) {
      const auto pending = start_ ? std::optional(start_->episode) : std::nullopt;
      switch (phase_.Abort(c.episode, pending)) {
        case AgentPhaseMachine::OnAbort::kIgnore:
          break;
        case AgentPhaseMachine::OnAbort::kForgetStart:
          start_.reset();  // never begun
          break;
        case AgentPhaseMachine::OnAbort::kRollBack:
          learner_.RollBackEpisode();  // its table and replay memory as the episode began
          DropAttempt();
          ctx_.log().info("episode {} aborted: table back to its start, nothing published", e);
          break;
      }
    }
  }
}

void AgentNode::HandleMerged() {
  for (auto& s : merged_.Take()) {
    if (!s.info.valid || !wire::IsMergedTableOf(s.data, id_)) continue;
    if (!merged_table_ || s.data.episode > merged_table_->episode) merged_table_ = s.data;
  }
}

void AgentNode::HandleRecords() {
  for (auto& s : records_.Take()) {
    if (!s.info.valid) continue;
    const auto& ids = s.data.absent_agent_ids;
    const auto it = std::find(ids.begin(), ids.end(), id_);
    if (it == ids.end()) continue;
    const auto k = static_cast<std::size_t>(it - ids.begin());
    recorded_absent_[s.data.episode] =
        k < s.data.absent_reasons.size() ? s.data.absent_reasons[k] : "no reason given";
  }
}

void AgentNode::AdoptMerged() {
  if (phase_.phase() != AgentPhase::kFinished) return;
  const std::uint32_t e = phase_.episode();
  if (const auto absent = recorded_absent_.find(e); absent != recorded_absent_.end()) {
    // No merged table comes for it (it is not among the merge's sources).
    phase_.Settled("recorded absent, it keeps its own table");
    ctx_.log().warn("Episode {} was recorded without agent {} ({}), so it keeps its own table.", e,
                    id_, absent->second);
    SavePolicyFile();
    return;
  }
  if (!merged_table_ || merged_table_->episode < e) return;
  phase_.Settled("its merged table is in");
  try {
    learner_.mutable_table().SetValues(
        MergedValues(*merged_table_, learner_.states().size(), learner_.actions().size()));
  } catch (const std::invalid_argument& bad) {
    ++rejected_;
    ctx_.log().error("rejected {} (keeping own table)", bad.what());
  }
  SavePolicyFile();
}

void AgentNode::SavePolicyFile() {
  if (policy_out_.empty()) return;
  try {
    const ReplayMemory memory = learner_.replay_memory();
    SavePolicy(policy_out_, learner_.table(),
               ProvenanceOf(ctx_.loaded_config(), id_, phase_.episode()), &memory);
  } catch (const std::exception& e) {
    ctx_.log().error("{}", e.what());
  }
}

void AgentNode::ResumeFromCheckpoint(std::uint32_t episode) {
  if (policy_out_.empty() || episode <= 1 || !std::filesystem::exists(policy_out_)) return;
  try {
    PolicyProvenance saved;
    ReplayMemory memory;
    QTable table = LoadPolicy(policy_out_, learner_.states().size(), learner_.actions().size(),
                              &saved, &memory);
    if (!SameRun(saved, ProvenanceOf(ctx_.loaded_config(), id_, 0)) || saved.episode >= episode) {
      ctx_.log().info("{}: a checkpoint of another run (episode {}): not resumed", policy_out_,
                      saved.episode);
      return;
    }
    learner_.mutable_table() = std::move(table);
    const std::size_t remembered = memory.episodes.size();
    learner_.RestoreReplayMemory(std::move(memory));
    ctx_.log().info(
        "START {}: resumed from checkpoint {} (its table after episode {}, {} remembered "
        "episode(s) for replay)",
        episode, policy_out_, saved.episode, remembered);
    tables_.Write(ToWire(id_, saved.episode, learner_.table()));
  } catch (const std::exception& e) {
    ++rejected_;
    ctx_.log().error("{}: not resumed, starting from the initial table [{} rejected]", e.what(),
                     rejected_);
  }
}

void AgentNode::BeginPending() {
  // Begin the next episode once the merged table of the previous one (if it shared) is in.
  if (!start_ || !phase_.CanBegin(start_->episode)) return;
  const auto begun = phase_.Begin(start_->episode);
  // A rerun of an aborted episode: the poses of the aborted attempt carry the same episode
  // number; the ABORT dropped them (DropAttempt), and in real time those written while the
  // ABORT was on its way are dropped here, so the first decision waits for the rerun's own
  // poses. (In lockstep the rerun's frame 0 may already be in: nothing is written between.)
  if (begun.drop_attempt) DropAttempt();
  if (begun.resume) ResumeFromCheckpoint(start_->episode);
  learner_.BeginEpisode(phase_.episode(), start_->seed);
  next_decision_ = dds::Clock::now();
  began_at_ = next_decision_;
  tally_.Begin(phase_.episode());
  stale_since_.reset();
  start_.reset();
  decided_ = decided_in_listener_ = 0;
}

bool AgentNode::TakePoses(const dds::Sample<wire::Frame>& s) {
  const wire::Frame& f = s.data;
  if (const std::string why = dds::FramePosesProblem(f); !why.empty()) {
    ++rejected_;
    ctx_.log().warn("rejected frame {} of episode {} (publication {:#x}): {} [{} rejected]",
                    f.number, f.episode, s.info.publication, why, rejected_);
    return false;
  }
  auto newer = [](const std::optional<wire::Pose>& have, const wire::Pose& p) {
    return !have || p.episode > have->episode ||
           (p.episode == have->episode && p.frame >= have->frame);
  };
  const auto robots = static_cast<std::int32_t>(ctx_.config().episode().agents());
  for (std::size_t i = 0; i < f.pose_entity_ids.size(); ++i) {
    const std::int32_t id = f.pose_entity_ids[i];
    const bool teammate = id >= 1 && id <= robots && id != id_;
    if (teammate && !wants_teammates_) continue;  // not observed: not even unpacked
    const wire::Pose p = dds::CarriedPose(f, i);
    if (const std::string why =
            dds::PoseProblem(p, ctx_.config().world(), ctx_.config().episode().agents());
        !why.empty()) {
      ++rejected_;  // of any entity: named, counted
      ctx_.log().warn(
          "rejected pose of entity {} (episode {}, frame {}, publication {:#x}): {} [{} "
          "rejected]",
          p.entity_id, p.episode, p.frame, s.info.publication, why, rejected_);
      continue;
    }
    if (p.entity_id != id_ && p.entity_id != wire::kInsectEntityId) {
      const auto mate = teammates_.find(p.entity_id);
      if (mate == teammates_.end() || newer(mate->second, p)) teammates_[p.entity_id] = p;
      continue;
    }
    const bool robot = p.entity_id == id_;
    auto& slot = robot ? robot_pose_ : insect_pose_;
    if (!newer(slot, p)) continue;
    if (!slot || slot->episode != p.episode || slot->frame != p.frame)
      (robot ? robot_seen_ : insect_seen_) = dds::Clock::now();
    slot = p;
  }
  return true;
}

std::optional<Observation> AgentNode::ObservationAt(std::uint32_t episode,
                                                    std::optional<std::uint32_t> frame,
                                                    std::uint32_t* frame_out) {
  auto at = [&](const std::optional<wire::Pose>& p) {
    return p && p->episode == episode && (!frame || p->frame == *frame);
  };
  if (!at(robot_pose_) || !at(insect_pose_)) return std::nullopt;
  if (frame_out) *frame_out = robot_pose_->frame;
  Observation o{Vec2(robot_pose_->x_mm, robot_pose_->y_mm),
                Vec2(insect_pose_->x_mm, insect_pose_->y_mm), goal_};
  // Teammates of the robot's own frame, in id order (the in-process runner's robot order): the
  // frame carries them all.
  for (const auto& [id, p] : teammates_) {
    if (p.episode == robot_pose_->episode && p.frame == robot_pose_->frame) {
      o.teammates.emplace_back(p.x_mm, p.y_mm);
    }
  }
  return o;
}

void AgentNode::FinishEpisode(const std::optional<Observation>& obs, bool terminated,
                              std::uint32_t frame) {
  const std::uint32_t e = phase_.episode();
  if (obs) learner_.EndEpisode(*obs, terminated && ctx_.config().episode().end_on_arrival());
  // Table first: the coordinator waits for both; stats complete the set.
  if (table_sink_) {
    table_sink_(id_, e, learner_.table());
  } else {
    tables_.Write(ToWire(id_, e, learner_.table()));
  }
  last_stats_ = ToWire(id_, e, learner_.stats());
  last_stats_->unobserved_frames = tally_.unobserved();
  last_stats_->remark = tally_.Remark();
  stats_.Write(*last_stats_);
  phase_.Finished(frame);
  if (delivery_.listening()) {
    ctx_.log().info("episode {}: {} of {} actions decided in the listener (thread {})", e,
                    decided_in_listener_, decided_, delivery_.listener_thread());
  }
  if (last_stats_->remark.empty()) {
    ctx_.log().info("episode {} done: {} iterations, average reward {:.4f}", e,
                    learner_.stats().iterations, learner_.stats().average_reward());
  } else {
    ctx_.log().info("episode {} done: {} iterations, average reward {:.4f}; incomplete: {}", e,
                    learner_.stats().iterations, learner_.stats().average_reward(),
                    last_stats_->remark);
  }
  if (e % ctx_.config().sharing().period_episodes() != 0) SavePolicyFile();
}

void AgentNode::Decide(const Observation& obs, std::uint32_t frame) {
  const Decision d = learner_.Act(obs);
  const bool first_in_run = !phase_.acted_in_run();
  phase_.Acted(frame);
  wire::Action a;
  a.agent_id = id_;
  a.episode = phase_.episode();
  a.frame = frame;
  a.action_index = static_cast<std::int32_t>(d.action);
  a.target_x_mm = d.hold ? obs.robot.x() : d.target.x();
  a.target_y_mm = d.hold ? obs.robot.y() : d.target.y();
  // The run's first action waits for its readers: the simulator or bridge, and
  // runtime.observers.
  if (first_in_run) ctx_.AwaitReaders(actions_.writer(), 1);
  actions_.Write(a);
  last_action_ = a;
  ++decided_;
  if (dds::StepDelivery::OnReceiveThread()) ++decided_in_listener_;
}

bool AgentNode::HandleFrame(const wire::Frame& f) {
  const auto obs = ObservationAt(f.episode, f.number);
  if (!obs) return false;
  if (f.truncated || f.terminated) {
    FinishEpisode(*obs, f.terminated, f.number);
  } else {
    Decide(*obs, f.number);
  }
  return true;
}

void AgentNode::RealTimeStep() {
  if (!phase_.running()) return;
  const std::uint32_t e = phase_.episode();
  if (pending_frame_ && pending_frame_->episode == e &&
      (pending_frame_->terminated || pending_frame_->truncated)) {
    auto obs = ObservationAt(e, pending_frame_->number);
    if (!obs) obs = ObservationAt(e, std::nullopt);
    if (!obs && !tally_.Remark().empty()) {
      ctx_.log().warn(
          "Agent {} ends episode {} without a single observation ({}), so it learned nothing "
          "in it.",
          id_, e, tally_.Remark());
    }
    FinishEpisode(obs, pending_frame_->terminated, pending_frame_->number);
    pending_frame_.reset();
    return;
  }
  const auto now = dds::Clock::now();
  if (now < next_decision_) return;
  const auto period = Seconds(ctx_.config().runtime().decision_period_s());
  std::uint32_t frame = 0;
  const auto obs = ObservationAt(e, std::nullopt, &frame);
  // One decision per frame: a decision period without a new frame (frames slower than
  // decisions) is skipped, not a second learning step on the same poses.
  const bool stale = PosesStale(now);  // says so once per outage, with or without obs
  if (obs && !stale && phase_.FreshFrame(frame)) Decide(*obs, frame);  // else: no poses yet
  next_decision_ += period;
  if (next_decision_ < now) next_decision_ = now + period;  // late: no backlog, no burst
}

std::string AgentNode::Unobserved(dds::Clock::time_point now) const {
  const double limit_s = ctx_.config().runtime().pose_stale_s();
  // A pose of an earlier episode is none: such an entity is unseen since the episode began.
  auto stale = [&](const std::optional<wire::Pose>& p, dds::Clock::time_point seen) {
    if (!p || p->episode != phase_.episode()) return true;
    return limit_s > 0 && now - seen > Seconds(limit_s);
  };
  const bool robot = stale(robot_pose_, robot_seen_);
  const bool insect = stale(insect_pose_, insect_seen_);
  const std::string r = "robot " + std::to_string(id_);
  return robot && insect ? r + " and the insect" : robot ? r : insect ? "the insect" : "";
}

bool AgentNode::PosesStale(dds::Clock::time_point now) {
  const double limit_s = ctx_.config().runtime().pose_stale_s();
  const std::string missing = Unobserved(now);
  if (!missing.empty()) {
    auto since = [&](const std::optional<wire::Pose>& p, dds::Clock::time_point seen) {
      return p && p->episode == phase_.episode() ? seen : began_at_;
    };
    const auto oldest =
        std::min(since(robot_pose_, robot_seen_), since(insect_pose_, insect_seen_));
    if (!stale_since_ && limit_s > 0 && now - oldest > Seconds(limit_s)) {
      stale_since_ = now;
      ++outages_;
      if (oldest == began_at_) {
        ctx_.log().warn(
            "episode {}: no new pose of {} for {:.2f} s, since the episode began "
            "(runtime.pose_stale_s {:.2f}): not acting until poses return [outage {}]",
            phase_.episode(), missing, SecondsOf(now - oldest), limit_s, outages_);
      } else {
        ctx_.log().warn(
            "episode {}: no new pose of {} for {:.2f} s (runtime.pose_stale_s {:.2f}): not "
            "acting until poses return [outage {}]",
            phase_.episode(), missing, SecondsOf(now - oldest), limit_s, outages_);
      }
    }
    return true;
  }
  if (stale_since_) {
    ctx_.log().info("episode {}: poses again after {:.2f} s without: acting", phase_.episode(),
                    SecondsOf(now - *stale_since_));
    stale_since_.reset();
  }
  return false;
}

void AgentNode::DropAttempt() {
  frames_.Take();
  robot_pose_.reset();
  insect_pose_.reset();
  teammates_.clear();
  pending_frame_.reset();
}

void AgentNode::TrackFrameWriters(const std::vector<dds::Sample<wire::Frame>>& frames) {
  frame_writers_.Update(frames_);
  for (const auto& s : frames) {
    if (!s.info.valid || !frame_writers_.Wrote(s.info.publication)) continue;
    if (frames_lost_since_) {
      ctx_.log().info("episode {}: frames again (a new frame writer, {:#x}) after {:.2f} s",
                      phase_.episode(), s.info.publication,
                      SecondsOf(dds::Clock::now() - *frames_lost_since_));
      frames_lost_since_.reset();
    }
  }
  const auto gone = frame_writers_.TakeLost();
  const std::optional<dds_instance_handle_t> lost =
      gone.empty() ? std::nullopt : std::optional(gone.back());
  if (!lost || frames_lost_since_) return;
  // A restarted simulator may be up (and writing) before the old one's lease ran out.
  const bool replaced = frame_writers_.written_alive() > 0;
  if (!replaced) frames_lost_since_ = dds::Clock::now();
  if (replaced) {
    ctx_.log().warn(
        "episode {} frame {}: the frame writer {:#x} lost liveliness (the simulator or tracker "
        "is gone): a new frame writer is already up",
        phase_.episode(), phase_.last_frame(), *lost);
  } else {
    ctx_.log().warn(
        "episode {} frame {}: the frame writer {:#x} lost liveliness (the simulator or tracker "
        "is gone): no frames, so no actions, until frames come again",
        phase_.episode(), phase_.last_frame(), *lost);
  }
}

void AgentNode::LockstepFrame() {
  if (!pending_frame_) return;
  const std::uint32_t e = phase_.episode();
  switch (phase_.Frame(pending_frame_->episode, pending_frame_->number)) {
    case AgentPhaseMachine::OnFrame::kIgnore:
      return;  // kept: its START may not have begun yet
    case AgentPhaseMachine::OnFrame::kSitOut:
      // This process started while the episode was under way (a restart after a crash): the
      // lockstep went on without it. It joins at the next START.
      ctx_.log().warn("episode {} is under way (frame {}): this agent joins at the next episode", e,
                      pending_frame_->number);
      phase_.SatOut(pending_frame_->number);
      pending_frame_.reset();
      return;
    case AgentPhaseMachine::OnFrame::kHandle: {
      if (dds::StepDelivery::OnReceiveThread()) {
        // The listener acts on every frame but those that may wait (agent_node.hpp).
        const bool final = pending_frame_->truncated || pending_frame_->terminated;
        if (final || !phase_.acted_in_run() || !HandleFrame(*pending_frame_)) {
          // Its action (if any) comes from the main thread: the others' need not wait for it.
          if (!final) actions_.Pass(id_, pending_frame_->episode, pending_frame_->number);
          delivery_.HandOff();
          return;
        }
        pending_frame_.reset();
        return;
      }
      // It carried its poses (TakePoses). Without this robot's and the insect's (a bad pose, a
      // rejected frame) there is nothing to act on yet: it stays pending, and the simulator
      // publishes the frame again after a second without every action.
      if (HandleFrame(*pending_frame_)) pending_frame_.reset();
      return;
    }
    case AgentPhaseMachine::OnFrame::kActionAgain:
      // The frame this agent acted on, published again: the simulator has no action from it
      // yet (it publishes a frame again only after a second without every action). The action
      // went out before the simulator's reader matched this writer (the run's first
      // AwaitReaders may be met by an observer's reader) or was lost: the same action again,
      // not a second learning step on the same frame.
      ctx_.log().info("episode {} frame {} published again: its action written again", e,
                      phase_.last_frame());
      if (last_action_) actions_.Write(*last_action_);
      pending_frame_.reset();
      return;
  }
}

int AgentNode::Run() {
  // Announce this id (statistics of episode 0, which no episode collects), after taking what
  // is already there: of two processes with one id, the later one finds the other and stops.
  if (CheckDuplicateId()) return 1;
  hello_ns_ = dds::StampNowNs();
  wire::EpisodeStats hello;
  hello.agent_id = id_;
  stats_.Write(hello);
  ctx_.log().info("agent {} ready: {} states x {} actions", id_, learner_.states().size(),
                  learner_.actions().size());
  delivery_.Listen(frames_, [this] { FrameStep(); });
  while (!ctx_.StopRequested()) {
    waitset_.Wait(real_time_ && phase_.running() ? next_decision_ : dds::In(1s));
    const auto lock = delivery_.Lock();
    delivery_.TakeHandOff();
    HandleControl();
    HandleMerged();
    HandleRecords();
    if (CheckDuplicateId()) {
      delivery_.Stop();  // a learner hosted with others: it acts on no frame after this
      actions_.Owes(id_, 0);
      return 1;
    }
    AdoptMerged();
    BeginPending();
    FrameStep();
  }
  delivery_.Stop();
  actions_.Owes(id_, 0);
  // The last episode's merged table may have come in just before the stop: keep it.
  HandleMerged();
  AdoptMerged();
  return delivery_.failed() ? 1 : 0;
}

void AgentNode::FrameStep() {
  auto frames = frames_.Take();
  TrackFrameWriters(frames);
  for (auto& s : frames) {
    if (!s.info.valid) continue;
    TakePoses(s);  // a rejected frame is still a frame: its number, its end
    pending_frame_ = s.data;
    if (real_time_ && phase_.running() && s.data.episode == phase_.episode() &&
        !s.data.truncated && !s.data.terminated) {
      tally_.Frame(s.data.number, Unobserved(dds::Clock::now()));
    }
  }
  if (real_time_) {
    RealTimeStep();
  } else {
    LockstepFrame();
  }
  ReportOwed();
}

void AgentNode::ReportOwed() {
  actions_.Owes(id_, !real_time_ && phase_.running() ? phase_.episode() : 0);
}

}  // namespace brids::agents
