#include "agents/node/agent_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "agents/node/learning_wire.hpp"
#include "agents/node/policy_file.hpp"
#include "idl/dds/sample_checks.hpp"

namespace brids::agents {

using namespace std::chrono_literals;

void AgentNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("--agent-id", f.agent_id, "this learner's id (1..episode.agents)")->required();
  app.add_option("--policy", f.policy,
                 "evaluation mode: act greedily on this saved table (overrides "
                 "learning.evaluation.policy_file)");
}

namespace {
std::int32_t CheckedId(const dds::NodeContext& ctx, int id) {
  const auto agents = static_cast<int>(ctx.config().episode().agents());
  if (id < 1 || id > agents) {
    throw config::ConfigError(ctx.loaded_config().file.string() + ": --agent-id " +
                              std::to_string(id) + " is not in this deployment (agents 1.." +
                              std::to_string(agents) + ")");
  }
  return id;
}

std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}
double SecondsOf(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

AgentNode::AgentNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      id_(CheckedId(ctx, flags.agent_id)),
      real_time_(ctx.config().runtime().mode() == config::Runtime::REAL_TIME),
      learner_(ctx.loaded_config(), static_cast<std::uint32_t>(id_)),
      goal_(ctx.config().world().goal().x_mm(), ctx.config().world().goal().y_mm()),
      control_(ctx.MakeReader(dds::kEpisodeTopic)),
      frames_(ctx.MakeReader(dds::kFrameTopic)),
      poses_(ctx.MakeReader(dds::kPoseTopic)),
      merged_(ctx.MakeReader(dds::kMergedQTableTopic)),
      records_(ctx.MakeReader(dds::kEpisodeRecordTopic)),
      actions_(ctx.MakeWriter(dds::kActionTopic, dds::kLearnerStrength, dds::AgentLabel(id_))),
      stats_(ctx.MakeWriter(dds::kEpisodeStatsTopic)),
      tables_(ctx.MakeWriter(dds::kQTableTopic)),
      all_stats_(ctx.MakeReader(dds::kEpisodeStatsTopic)),
      waitset_(ctx.MakeWaitSet()) {
  waitset_.AttachData(control_);
  waitset_.AttachData(frames_);
  // Not the poses. The simulator (or tracker) writes brids/frame after every pose of a frame,
  // so the frame is the one wake-up per frame; waking on each of the N+1 poses cost every agent
  // N+2 wake-ups and O(N^2) sample copies per frame (in real time at 30 agents and 50 Hz the
  // simulator managed 5 frames/s instead of 50; tests/soak). Lockstep: a frame whose poses are
  // not all in yet waits on the pose reader in Run(); real time: decisions take the newest.
  waitset_.AttachStatus(frames_);  // a frame writer (the simulator) dying wakes it
  waitset_.AttachData(merged_);
  waitset_.AttachData(records_);
  waitset_.AttachData(all_stats_);
  const std::string policy =
      !flags.policy.empty()
          ? flags.policy
          : PolicyPathFor(ctx.config().learning().evaluation().policy_file(), id_);
  if (!policy.empty()) {
    learner_.mutable_table() =
        LoadPolicy(policy, learner_.states().size(), learner_.actions().size());
    learner_.SetEvaluationMode(true);
    evaluating_ = true;
    ctx_.log().info("evaluation mode: greedy on {} (no exploration, no learning)", policy);
  } else if (!ctx.config().run().out_dir().empty()) {
    policy_out_ = ctx.config().run().out_dir() + "/policy_agent" + std::to_string(id_) + ".pb";
  }
}

bool AgentNode::CheckDuplicateId() {
  bool yield = false;
  for (auto& s : all_stats_.Take()) {
    if (!s.info.valid || s.data.agent_id != id_ || s.info.publication == stats_.instance_handle()) {
      continue;
    }
    // The other process was there first if it is past its announcement (episode > 0, or the
    // answer below: iterations > 0) or announced earlier.
    const bool first = s.data.episode > 0 || s.data.iterations > 0 || hello_ns_ == 0 ||
                       s.info.source_timestamp_ns < hello_ns_;
    if (duplicates_.insert(s.info.publication).second) {
      ++rejected_;
      ctx_.log().error(
          "duplicate agent id {}: another process (publication {:#x}) also runs as agent {}; {} "
          "[{} rejected]",
          id_, s.info.publication, id_,
          first ? "it was first, this process stops" : "it started later and should stop",
          rejected_);
    }
    yield |= first;
    // Answer a later one (its announcement may have replaced ours in its keep-last-1 reader).
    if (!first) answered_.emplace(s.info.publication, dds::Clock::time_point{});
  }
  if (yield || answered_.empty()) return yield;
  stats_writers_.Update(all_stats_);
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
    if (c.phase == wire::EpisodePhase::kStart &&
        (c.episode > episode_ || (c.episode == episode_ && aborted_))) {
      if (!real_time_ && c.episode > episode_ && !episode_done_ && episode_ > 0) {
        // Lockstep: the coordinator went on, so episode_ is over without this agent (it began
        // it from the START on the bus after its last frame, or it was counted gone).
        ctx_.log().warn("episode {} went on without this agent (START {} is here): it joins there",
                        episode_, c.episode);
        episode_done_ = true;
        adopted_ = episode_;  // no merged table of an episode it sat out
        pending_frame_.reset();
      }
      start_ = c;
    } else if (c.phase == wire::EpisodePhase::kAbort) {
      if (start_ && start_->episode == c.episode) {
        start_.reset();  // never begun
      } else if (c.episode == episode_ && !aborted_ && episode_ > 0) {
        learner_.mutable_table() = episode_start_table_;
        episode_done_ = true;
        aborted_ = true;
        DropAttempt();
        ctx_.log().info("episode {} aborted: table back to its start, nothing published", episode_);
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
  const std::uint32_t period = ctx_.config().sharing().period_episodes();
  if (evaluating_ || !episode_done_ || aborted_ || episode_ == 0 || episode_ % period != 0 ||
      adopted_ >= episode_) {
    return;
  }
  if (const auto absent = recorded_absent_.find(episode_); absent != recorded_absent_.end()) {
    // No merged table comes for it (it is not among the merge's sources).
    adopted_ = episode_;
    ctx_.log().warn("Episode {} was recorded without agent {} ({}), so it keeps its own table.",
                    episode_, id_, absent->second);
    SavePolicyFile();
    return;
  }
  if (!merged_table_ || merged_table_->episode < episode_) return;
  adopted_ = episode_;
  try {
    learner_.mutable_table().SetValues(
        MergedValues(*merged_table_, learner_.states().size(), learner_.actions().size()));
  } catch (const std::invalid_argument& e) {
    ++rejected_;
    ctx_.log().error("rejected {} (keeping own table)", e.what());
  }
  SavePolicyFile();
}

void AgentNode::SavePolicyFile() {
  if (policy_out_.empty()) return;
  try {
    SavePolicy(policy_out_, learner_.table(), ProvenanceOf(ctx_.loaded_config(), id_, episode_));
  } catch (const std::exception& e) {
    ctx_.log().error("{}", e.what());
  }
}

void AgentNode::ResumeFromCheckpoint(std::uint32_t episode) {
  if (policy_out_.empty() || episode <= 1 || !std::filesystem::exists(policy_out_)) return;
  try {
    PolicyProvenance saved;
    QTable table =
        LoadPolicy(policy_out_, learner_.states().size(), learner_.actions().size(), &saved);
    if (!SameRun(saved, ProvenanceOf(ctx_.loaded_config(), id_, 0)) || saved.episode >= episode) {
      ctx_.log().info("{}: a checkpoint of another run (episode {}): not resumed", policy_out_,
                      saved.episode);
      return;
    }
    learner_.mutable_table() = std::move(table);
    adopted_ = saved.episode;
    ctx_.log().info("START {}: resumed from checkpoint {} (its table after episode {})", episode,
                    policy_out_, saved.episode);
    tables_.Write(ToWire(id_, saved.episode, learner_.table()));
  } catch (const std::exception& e) {
    ++rejected_;
    ctx_.log().error("{}: not resumed, starting from the initial table [{} rejected]", e.what(),
                     rejected_);
  }
}

void AgentNode::BeginPending() {
  // Begin the next episode once the merged table of the previous one (if it shared) is in.
  if (!start_ || !episode_done_) return;
  const std::uint32_t prev = start_->episode - 1;
  const std::uint32_t period = ctx_.config().sharing().period_episodes();
  const bool needs_merge =
      !evaluating_ && prev >= 1 && prev % period == 0 && prev == episode_ && !aborted_;
  if (needs_merge && adopted_ < prev) return;
  // A rerun of an aborted episode: the poses of the aborted attempt carry the same episode
  // number; the ABORT dropped them (DropAttempt), and in real time those written while the
  // ABORT was on its way are dropped here, so the first decision waits for the rerun's own
  // poses. (In lockstep the rerun's frame 0 may already be in: nothing is written between.)
  if (real_time_ && aborted_ && start_->episode == episode_) DropAttempt();
  if (!begun_ && !evaluating_ && !real_time_) ResumeFromCheckpoint(start_->episode);
  begun_ = true;
  episode_ = start_->episode;
  learner_.BeginEpisode(episode_, start_->seed);
  episode_start_table_ = learner_.table();
  episode_done_ = false;
  aborted_ = false;
  last_frame_ = 0;
  acted_in_episode_ = false;
  next_decision_ = dds::Clock::now();
  began_at_ = next_decision_;
  tally_.Begin(episode_);
  stale_since_.reset();
  start_.reset();
  ctx_.log().debug("episode {} begins", episode_);
}

void AgentNode::TakePoses() {
  auto newer = [](const std::optional<wire::Pose>& have, const wire::Pose& p) {
    return !have || p.episode > have->episode ||
           (p.episode == have->episode && p.frame >= have->frame);
  };
  for (const auto& s : poses_.Take()) {
    const wire::Pose& p = s.data;
    if (!s.info.valid) continue;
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
    if (p.entity_id != id_ && p.entity_id != wire::kInsectEntityId) continue;  // not observed
    const bool robot = p.entity_id == id_;
    auto& slot = robot ? robot_pose_ : insect_pose_;
    if (!newer(slot, p)) continue;
    if (!slot || slot->episode != p.episode || slot->frame != p.frame)
      (robot ? robot_seen_ : insect_seen_) = dds::Clock::now();
    slot = p;
  }
}

std::optional<Observation> AgentNode::ObservationAt(std::uint32_t episode,
                                                    std::optional<std::uint32_t> frame,
                                                    std::uint32_t* frame_out) {
  TakePoses();
  auto at = [&](const std::optional<wire::Pose>& p) {
    return p && p->episode == episode && (!frame || p->frame == *frame);
  };
  if (!at(robot_pose_) || !at(insect_pose_)) return std::nullopt;
  if (frame_out) *frame_out = robot_pose_->frame;
  return Observation{Vec2(robot_pose_->x_mm, robot_pose_->y_mm),
                     Vec2(insect_pose_->x_mm, insect_pose_->y_mm), goal_};
}

void AgentNode::FinishEpisode(const std::optional<Observation>& obs, bool terminated) {
  if (obs) learner_.EndEpisode(*obs, terminated && ctx_.config().episode().end_on_arrival());
  // Table first: the coordinator waits for both; stats complete the set.
  tables_.Write(ToWire(id_, episode_, learner_.table()));
  last_stats_ = ToWire(id_, episode_, learner_.stats());
  last_stats_->unobserved_frames = tally_.unobserved();
  last_stats_->remark = tally_.Remark();
  stats_.Write(*last_stats_);
  episode_done_ = true;
  ctx_.log().info("episode {} done: {} iterations, average reward {:.4f}{}", episode_,
                  learner_.stats().iterations, learner_.stats().average_reward(),
                  last_stats_->remark.empty() ? "" : "; incomplete: " + last_stats_->remark);
  if (episode_ % ctx_.config().sharing().period_episodes() != 0) SavePolicyFile();
}

void AgentNode::Decide(const Observation& obs, std::uint32_t frame) {
  const Decision d = learner_.Act(obs);
  acted_in_episode_ = true;
  wire::Action a;
  a.agent_id = id_;
  a.episode = episode_;
  a.frame = frame;
  a.action_index = static_cast<std::int32_t>(d.action);
  a.target_x_mm = d.hold ? obs.robot.x() : d.target.x();
  a.target_y_mm = d.hold ? obs.robot.y() : d.target.y();
  if (!wrote_action_) {
    ctx_.AwaitReaders(actions_, 1);  // the simulator or bridge, and runtime.observers
    wrote_action_ = true;
  }
  actions_.Write(a);
  last_action_ = a;
}

bool AgentNode::HandleFrame(const wire::Frame& f) {
  const auto obs = ObservationAt(f.episode, f.number);
  if (!obs) return false;
  last_frame_ = f.number;
  if (f.truncated || f.terminated) {
    FinishEpisode(*obs, f.terminated);
  } else {
    Decide(*obs, f.number);
  }
  return true;
}

void AgentNode::RealTimeStep() {
  if (episode_done_) return;
  if (pending_frame_ && pending_frame_->episode == episode_ &&
      (pending_frame_->terminated || pending_frame_->truncated)) {
    auto obs = ObservationAt(episode_, pending_frame_->number);
    if (!obs) obs = ObservationAt(episode_, std::nullopt);
    if (!obs && !tally_.Remark().empty()) {
      ctx_.log().warn(
          "Agent {} ends episode {} without a single observation ({}), so it learned nothing "
          "in it.",
          id_, episode_, tally_.Remark());
    }
    FinishEpisode(obs, pending_frame_->terminated);
    pending_frame_.reset();
    return;
  }
  const auto now = dds::Clock::now();
  if (now < next_decision_) return;
  const auto period = Seconds(ctx_.config().runtime().decision_period_s());
  std::uint32_t frame = 0;
  const auto obs = ObservationAt(episode_, std::nullopt, &frame);
  // One decision per frame: a decision period without a new frame (frames slower than
  // decisions) is skipped, not a second learning step on the same poses.
  const bool fresh_frame = !acted_in_episode_ || frame != last_frame_;
  const bool stale = PosesStale(now);  // says so once per outage, with or without obs
  if (obs && !stale && fresh_frame) {  // else: no poses of this episode yet
    Decide(*obs, frame);
    last_frame_ = frame;
  }
  next_decision_ += period;
  if (next_decision_ < now) next_decision_ = now + period;  // late: no backlog, no burst
}

std::string AgentNode::Unobserved(dds::Clock::time_point now) const {
  const double limit_s = ctx_.config().runtime().pose_stale_s();
  // A pose of an earlier episode is none: such an entity is unseen since the episode began.
  auto stale = [&](const std::optional<wire::Pose>& p, dds::Clock::time_point seen) {
    if (!p || p->episode != episode_) return true;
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
      return p && p->episode == episode_ ? seen : began_at_;
    };
    const auto oldest =
        std::min(since(robot_pose_, robot_seen_), since(insect_pose_, insect_seen_));
    if (!stale_since_ && limit_s > 0 && now - oldest > Seconds(limit_s)) {
      stale_since_ = now;
      ++outages_;
      ctx_.log().warn(
          "episode {}: no new pose of {} for {:.2f} s{} (runtime.pose_stale_s {:.2f}): not "
          "acting until poses return [outage {}]",
          episode_, missing, SecondsOf(now - oldest),
          oldest == began_at_ ? ", since the episode began" : "", limit_s, outages_);
    }
    return true;
  }
  if (stale_since_) {
    ctx_.log().info("episode {}: poses again after {:.2f} s without: acting", episode_,
                    SecondsOf(now - *stale_since_));
    stale_since_.reset();
  }
  return false;
}

void AgentNode::DropAttempt() {
  poses_.Take();
  frames_.Take();
  robot_pose_.reset();
  insect_pose_.reset();
  pending_frame_.reset();
}

void AgentNode::TrackFrameWriters(const std::vector<dds::Sample<wire::Frame>>& frames) {
  live_frames_.Update(frames_);
  for (const auto& s : frames) {
    if (!s.info.valid || !frame_writers_.insert(s.info.publication).second) continue;
    if (frames_lost_since_) {
      ctx_.log().info("episode {}: frames again (a new frame writer, {:#x}) after {:.2f} s",
                      episode_, s.info.publication,
                      SecondsOf(dds::Clock::now() - *frames_lost_since_));
      frames_lost_since_.reset();
    }
  }
  std::optional<dds_instance_handle_t> lost;
  for (auto it = frame_writers_.begin(); it != frame_writers_.end();) {
    if (live_frames_.Alive(*it)) {
      ++it;
    } else {
      lost = *it;
      it = frame_writers_.erase(it);
    }
  }
  if (!lost || frames_lost_since_) return;
  // A restarted simulator may be up (and writing) before the old one's lease ran out.
  const bool replaced = !frame_writers_.empty();
  if (!replaced) frames_lost_since_ = dds::Clock::now();
  ctx_.log().warn(
      "episode {} frame {}: the frame writer {:#x} lost liveliness (the simulator or tracker is "
      "gone): {}",
      episode_, last_frame_, *lost,
      replaced ? "a new frame writer is already up"
               : "no frames, so no actions, until frames come again");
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
  while (!ctx_.StopRequested()) {
    waitset_.Wait(real_time_ && !episode_done_ ? next_decision_ : dds::In(1s));
    HandleControl();
    HandleMerged();
    HandleRecords();
    if (CheckDuplicateId()) return 1;
    AdoptMerged();
    BeginPending();
    auto frames = frames_.Take();
    TrackFrameWriters(frames);
    for (auto& s : frames) {
      if (!s.info.valid) continue;
      pending_frame_ = s.data;
      if (real_time_ && !episode_done_ && s.data.episode == episode_ && !s.data.truncated &&
          !s.data.terminated) {
        TakePoses();  // a frame's poses come before it
        tally_.Frame(s.data.number, Unobserved(dds::Clock::now()));
      }
    }
    if (!real_time_ && !wrote_action_ && !episode_done_ && pending_frame_ &&
        pending_frame_->episode == episode_ && pending_frame_->number > 0) {
      // This process started while the episode was under way (a restart after a crash): the
      // lockstep went on without it. It joins at the next START.
      ctx_.log().warn("episode {} is under way (frame {}): this agent joins at the next episode",
                      episode_, pending_frame_->number);
      episode_done_ = true;
      adopted_ = episode_;  // no merged table of an episode it sat out
      pending_frame_.reset();
    }
    if (real_time_) {
      RealTimeStep();
    } else if (pending_frame_ && !episode_done_ && pending_frame_->episode == episode_ &&
               (pending_frame_->number > last_frame_ ||
                (pending_frame_->number == 0 && !acted_in_episode_))) {
      // Its poses were written before it: if they are not all in yet, they are on their way.
      bool handled = HandleFrame(*pending_frame_);
      for (const auto until = dds::In(1s);
           !handled && !ctx_.StopRequested() && dds::Clock::now() < until;) {
        poses_.WaitForData(dds::In(5ms));
        handled = HandleFrame(*pending_frame_);
      }
      if (handled) pending_frame_.reset();
    } else if (pending_frame_ && !episode_done_ && acted_in_episode_ && last_action_ &&
               pending_frame_->episode == episode_ && pending_frame_->number == last_frame_ &&
               last_action_->episode == episode_ && last_action_->frame == last_frame_) {
      // The frame this agent acted on, published again: the simulator has no action from it
      // yet (it publishes a frame again only after a second without every action). The action
      // went out before the simulator's reader matched this writer (the run's first
      // AwaitReaders may be met by an observer's reader) or was lost: the same action again,
      // not a second learning step on the same frame.
      ctx_.log().info("episode {} frame {} published again: its action written again", episode_,
                      last_frame_);
      actions_.Write(*last_action_);
      pending_frame_.reset();
    }
  }
  // The last episode's merged table may have come in just before the stop: keep it.
  HandleMerged();
  AdoptMerged();
  return 0;
}

}  // namespace brids::agents
