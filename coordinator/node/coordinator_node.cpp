#include "coordinator/node/coordinator_node.hpp"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <iostream>
#include <utility>

#include "agents/learning/state_space.hpp"
#include "agents/node/learning_wire.hpp"
#include "agents/node/partial_sum_wire.hpp"
#include "coordinator/coordinator_lines.hpp"
#include "coordinator/episode_report.hpp"

namespace brids::coordinator {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;  // dds::Clock is the steady clock too

namespace {
dds::Deadline InSeconds(double s) {
  return dds::In(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s)));
}
}  // namespace

void CoordinatorNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("--out", f.out_dir, "directory for episodes.csv (default: run.out_dir)");
  app.add_flag("--json", f.json, "print the run summary as one JSON object instead of the table");
  // --quiet is the runtime's (logs at warn and above); it also drops the table on stdout.
}

CoordinatorNode::CoordinatorNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      flags_(flags),
      out_dir_(flags.out_dir.empty() ? ctx.config().run().out_dir() : flags.out_dir),
      coordinator_(ctx.loaded_config()),
      agents_(ctx.config().episode().agents()),
      states_(agents::StateSpace(ctx.config().learning().state()).size()),
      actions_(agents::ActionSet(ctx.config().learning().actions()).size()),
      control_(ctx.MakeWriter(dds::kEpisodeTopic)),
      merged_(ctx.MakeWriter(dds::kMergedQTableTopic)),
      records_(ctx.MakeWriter(dds::kEpisodeRecordTopic)),
      frames_(ctx.MakeReader(dds::kFrameSampledTopic)),
      // A few samples per agent: a bad or stale one (another writer's, for the agent's id)
      // arriving after the agent's own must not replace it before it is taken.
      stats_(ctx.MakeReader(dds::kEpisodeStatsTopic, kContributionDepth)),
      tables_(ctx.MakeReader(dds::kQTableTopic, kContributionDepth)),
      real_time_(ctx.config().runtime().mode() == config::Runtime::REAL_TIME),
      estop_(ctx, "the coordinator's frame-stall clock"),
      waitset_(ctx.MakeWaitSet()),
      phase_(ctx.config().episode().episodes(),
             [&ctx](const std::string& line) { ctx.log().debug("{}", line); }),
      checkpoint_file_(out_dir_.empty() ? std::filesystem::path()
                                        : std::filesystem::path(out_dir_) / "coordinator.ckpt"),
      run_(RunIdentity::Of(ctx.loaded_config())),
      stats_writers_(1, static_cast<std::int32_t>(agents_)),
      table_writers_(1, static_cast<std::int32_t>(agents_)),
      agent_writers_(agents_) {
  waitset_.AttachData(frames_);
  waitset_.AttachData(stats_);
  waitset_.AttachStatus(stats_);  // an agent's writer dying wakes it
  waitset_.AttachData(tables_);
  if (ctx.config().sharing().partial_sums()) {
    partial_kind_ = agents::PartialKindOf(ctx.config().sharing().strategy());
    if (partial_kind_) {
      partials_.emplace(ctx.MakeReader(dds::kPartialQTableTopic, kContributionDepth));
      waitset_.AttachData(*partials_);
    } else {
      ctx.log().info(
          "sharing.partial_sums: strategy {} has no partial sums; every learner "
          "sends its own table",
          ctx.config().sharing().strategy());
    }
  }
  estop_.AttachTo(waitset_);  // an e-stop or an operator command wakes it
  if (!real_time_) {
    waitset_.AttachStatus(frames_);  // the simulator's frame writer dying wakes it
    if (ctx.config().perception().in_the_loop()) {
      truth_.emplace(ctx.MakeReader(dds::kTruthTopic));
      waitset_.AttachStatus(*truth_);  // its truth writer dying, in the loop
    }
  }
}

int CoordinatorNode::Run() {
  for (;;) {
    if (ctx_.StopRequested()) phase_.Stop();
    switch (phase_.phase()) {
      case CoordinatorPhase::kDeploying:
        Deploy();
        break;
      case CoordinatorPhase::kStarting:
        Start();
        break;
      case CoordinatorPhase::kRunning:
      case CoordinatorPhase::kCollecting:
        Collect();
        break;
      case CoordinatorPhase::kInterrupted:
        Interrupted();
        break;
      case CoordinatorPhase::kEnded:
        return End();
      case CoordinatorPhase::kFailed:
      case CoordinatorPhase::kStopped:
        AwaitControlAcks();  // an ABORT just written reaches its readers
        return phase_.exit_code();
    }
  }
}

void CoordinatorNode::Deploy() {
  bool timed_out = false;
  if (!WaitForAgents(timed_out)) {
    if (timed_out) phase_.DeploymentMissing();
    return;  // (stopped: Run sees it)
  }
  phase_.DeploymentUp(ResumeOrStart());
  run_start_ = Clock::now();
}

void CoordinatorNode::Start() {
  const std::uint32_t n = phase_.episode();
  const bool resumed_mid_episode = real_time_ && n == phase_.first() && n > 1 && UnderWay(n);
  if (real_time_ && !resumed_mid_episode && !WaitForOperatorStart(n)) return;  // stopped
  std::vector<std::uint32_t> taking_part = AgentsFor(n);
  agent_writers_.Begin(taking_part);
  frame_writers_.Start(frames_);
  if (truth_) truth_writers_.Start(*truth_);
  WriteControl(n, wire::EpisodePhase::kStart, taking_part);
  const auto& rt = ctx_.config().runtime();
  // The stall clock runs from here (the START written; the previous control acknowledged).
  collection_.emplace(
      n, agents_, std::move(taking_part),
      EpisodeCollection::Timeouts{std::chrono::duration<double>(rt.collect_timeout_s()),
                                  std::chrono::duration<double>(rt.frame_stall_timeout_s())},
      Clock::now());
  last_frame_ = 0;
  last_log_ = Clock::now();
  phase_.Started();
}

void CoordinatorNode::WriteControl(std::uint32_t episode, wire::EpisodePhase phase,
                                   const std::vector<std::uint32_t>& taking_part) {
  wire::EpisodeControl c;
  c.episode = episode;
  c.phase = phase;
  c.seed = coordinator_.EpisodeSeed(episode);
  c.strategy = coordinator_.strategy().name();
  c.stamp_ns = dds::StampNowNs();
  for (std::uint32_t id : taking_part) c.agent_ids.push_back(static_cast<std::int32_t>(id));
  // Keep-last 1 (what a late joiner gets): a control must not replace the one before it until
  // every reader has that one. So the wait is for the previous control, before this one is
  // written, and not after each write: Cyclone's readers acknowledge on the writer's periodic
  // heartbeat, up to 100 ms after the write, and an episode of 30 agents x 100 frames is over
  // by then. Waiting after the START kept the coordinator from collecting that episode, and
  // from merging it, until then (tests/bench/README.md "2026-12-24: the START's
  // acknowledgements"). END, the last one, is waited for at once: the node exits after it.
  AwaitControlAcks();
  control_.Write(c);
  unacked_control_ = episode;
  if (phase == wire::EpisodePhase::kEnd) AwaitControlAcks();
}

void CoordinatorNode::AwaitControlAcks() {
  if (!unacked_control_) return;
  if (!control_.WaitForAcks(dds::In(1s))) {
    ctx_.log().warn("episode {} control: not every reader acknowledged it within 1 s",
                    *unacked_control_);
  }
  unacked_control_.reset();
}

bool CoordinatorNode::WaitForOperatorStart(std::uint32_t episode) {
  if (ctx_.config().runtime().auto_start()) return true;
  ctx_.log().info("episode {}: waiting for the operator (START_EPISODE on brids/operator)",
                  episode);
  while (!ctx_.StopRequested()) {
    for (const wire::OperatorCommand& c : estop_.Update()) {
      if (c.command == wire::OperatorCommandKind::kStartEpisode) {
        ctx_.log().info("episode {}: started by operator {}", episode, c.source_id);
        return true;
      }
      if (c.command == wire::OperatorCommandKind::kAbortEpisode) {
        ctx_.log().warn("operator {}: ABORT_EPISODE with no episode running: ignored", c.source_id);
      }
    }
    waitset_.Wait(dds::In(1s));
  }
  return false;
}

bool CoordinatorNode::UnderWay(std::uint32_t episode) {
  bool running = false;
  dds::internal::PollUntil(
      [&] {
        for (const auto& s : frames_.Read()) {  // read, not taken: Collect takes them
          running |=
              s.info.valid && s.data.episode == episode && !s.data.truncated && !s.data.terminated;
        }
        return running;
      },
      dds::In(2s), 20ms);
  if (running) {
    ctx_.log().info("episode {} is under way (started before this coordinator): collecting it",
                    episode);
  }
  return running;
}

bool CoordinatorNode::WaitForAgents(bool& timed_out) {
  // Every agent writes its statistics (its own writer: labelled, WriterLiveness); the
  // simulator writes frames.
  const double timeout_s = ctx_.config().runtime().start_timeout_s();
  const dds::Deadline deadline = InSeconds(timeout_s);
  auto next_log = dds::Clock::now();
  while (!ctx_.StopRequested()) {
    const auto matched = stats_.Matched().current;  // before the update: a later one wakes
    OwnStats(stats_.Read());
    std::vector<std::uint32_t> missing_ids;
    for (std::uint32_t id = 1; id <= agents_; ++id) {
      if (!stats_writers_.AnyAlive(static_cast<std::int32_t>(id))) missing_ids.push_back(id);
    }
    // In the loop the frames are the tracker's: the simulator is its truth writer.
    const auto sim_up = truth_ ? std::min(frames_.Matched().current, truth_->Matched().current)
                               : frames_.Matched().current;
    if (missing_ids.empty() && sim_up >= 1) {
      // Episode control is kept for late joiners, but only the newest: the first START must
      // reach the agents, the simulator and runtime.observers before the next replaces it.
      ctx_.AwaitReaders(control_, agents_ + 1);
      return true;
    }
    if (dds::Clock::now() >= deadline) {
      std::vector<std::string> nodes;
      if (frames_.Matched().current == 0) nodes.push_back(truth_ ? "the tracker" : "the simulator");
      if (truth_ && truth_->Matched().current == 0) nodes.push_back("the simulator");
      ctx_.log().error("{}", lines::DeploymentMissing(timeout_s, missing_ids, nodes));
      timed_out = true;
      return false;
    }
    if (dds::Clock::now() >= next_log) {
      ctx_.log().info("waiting for the deployment: {} of {} agents, {} simulator",
                      agents_ - missing_ids.size(), agents_, sim_up);
      next_log = dds::Clock::now() + 2s;
    }
    const dds::Deadline until = std::min(deadline, dds::In(2s));
    if (missing_ids.empty()) {
      frames_.WaitForWriters(1, until);  // the agents are up: wait for the frame writer
      if (truth_) truth_->WaitForWriters(1, until);
    } else {
      stats_.WaitForWriters(matched + 1, until);  // another writer of statistics
    }
  }
  return false;
}

void CoordinatorNode::Foreign(const char* what, std::int32_t agent,
                              dds_instance_handle_t publication) {
  if (!foreign_writers_.insert(publication).second) return;
  ctx_.log().warn("{}", lines::ForeignWriter(what, agent, publication, foreign_writers_.size()));
}

std::vector<dds::Sample<wire::EpisodeStats>> CoordinatorNode::OwnStats(
    std::vector<dds::Sample<wire::EpisodeStats>> samples) {
  stats_writers_.Update(stats_);
  std::erase_if(samples, [&](const dds::Sample<wire::EpisodeStats>& s) {
    if (!s.info.valid || stats_writers_.KeyOf(s.info.publication) == s.data.agent_id) return false;
    Foreign("statistics", s.data.agent_id, s.info.publication);
    return true;
  });
  for (const auto& s : samples) {
    if (!s.info.valid || !stats_writers_.Wrote(s.info.publication)) continue;
    if (agent_writers_.Announced(static_cast<std::uint32_t>(s.data.agent_id), s.info.publication)) {
      ctx_.log().info("agent {}: a new process announced itself (writer {:#x})", s.data.agent_id,
                      s.info.publication);
    }
  }
  for (std::uint32_t id : agent_writers_.Lost(stats_writers_.TakeLost())) {
    ctx_.log().warn("agent {} is gone (its statistics writer lost liveliness)", id);
  }
  return samples;
}

std::vector<std::uint32_t> CoordinatorNode::AgentsFor(std::uint32_t episode) {
  std::vector<std::uint32_t> all;
  for (std::uint32_t id = 1; id <= agents_; ++id) all.push_back(id);
  if (episode == 1 && records_done_.empty()) return all;  // WaitForAgents saw every one
  OwnStats(stats_.Read());
  std::vector<std::uint32_t> gone = agent_writers_.Down();
  if (!gone.empty()) {
    const double wait_s = ctx_.config().runtime().rejoin_wait_s();
    ctx_.log().info("episode {}: waiting up to {:.1f} s for agents {} to come back", episode,
                    wait_s, fmt::join(gone, ", "));
    const auto until = InSeconds(wait_s);
    while (!gone.empty() && !ctx_.StopRequested() && dds::Clock::now() < until) {
      waitset_.Wait(std::min(until, dds::In(100ms)));
      OwnStats(stats_.Read());
      gone = agent_writers_.Down();
    }
    if (!gone.empty()) {
      ctx_.log().warn("episode {}: starting without agents {} (not back)", episode,
                      fmt::join(gone, ", "));
    }
  }
  std::erase_if(
      all, [&](std::uint32_t id) { return std::find(gone.begin(), gone.end(), id) != gone.end(); });
  return all;
}

bool CoordinatorNode::OfEpisode(const char* what, std::int32_t agent, std::uint32_t of,
                                std::uint32_t episode) {
  if (of == episode) return true;
  if (of > episode) {
    ++rejected_;
    ctx_.log().warn(
        "rejected {} from agent {} for episode {}: episode {} is being collected [{} "
        "rejected]",
        what, agent, of, episode, rejected_);
  } else if (of > 0) {  // 0: an agent's announcement
    ctx_.log().info("{} from agent {} for episode {} is stale (collecting {}): not used", what,
                    agent, of, episode);
  }
  return false;
}

void CoordinatorNode::Collect() {
  EpisodeCollection& c = *collection_;
  const std::uint32_t episode = c.episode();
  for (auto& s : frames_.Take()) {
    if (!s.info.valid || s.data.episode != episode) continue;
    frame_writers_.seen.insert(s.info.publication);
    last_frame_ = std::max(last_frame_, s.data.number);
    c.Frame(s.data.number, Clock::now());
    if (s.data.truncated || s.data.terminated) {
      EpisodeOutcome o;
      if (s.data.arrival_frame != 0) o.arrival_iteration = s.data.arrival_frame;
      o.iterations = s.data.number;
      o.mean_goal_distance_mm = s.data.mean_insect_goal_distance_mm;
      c.FinalFrame(o, Clock::now());
    }
  }
  if (truth_) {
    for (auto& s : truth_->Take()) {  // only who writes it matters here
      if (s.info.valid && s.data.episode == episode) truth_writers_.seen.insert(s.info.publication);
    }
  }
  const auto commands = estop_.Update();
  c.EStop(estop_.engaged(), Clock::now());
  const bool final_in = c.outcome().has_value();
  std::string node, writer;
  if (!real_time_ && !final_in && SimulatorGone(node, writer)) {
    ctx_.log().warn("{}", lines::FrameSourceLost(episode, node, writer, last_frame_));
    WriteControl(episode, wire::EpisodePhase::kAbort);
    phase_.SimulatorLost();
    return;
  }
  for (const wire::OperatorCommand& o : commands) {
    if (!real_time_) break;  // (lockstep: the operator starts and aborts nothing)
    if (o.command == wire::OperatorCommandKind::kAbortEpisode && !final_in) {
      WriteControl(episode, wire::EpisodePhase::kAbort);
      ctx_.log().info(
          "episode {} aborted by operator {}: discarded (not scored, merged or recorded); "
          "the next START runs it again",
          episode, o.source_id);
      phase_.OperatorAbort();
      return;
    }
    if (o.command == wire::OperatorCommandKind::kStartEpisode) {
      ctx_.log().warn("operator {}: START_EPISODE while episode {} runs: ignored", o.source_id,
                      episode);
    }
  }
  table_writers_.Update(tables_);
  for (auto& s : tables_.Take()) {
    if (!s.info.valid || !OfEpisode("Q-table", s.data.agent_id, s.data.episode, episode)) continue;
    try {
      if (s.data.agent_id < 1 || s.data.agent_id > static_cast<std::int32_t>(agents_)) {
        throw std::invalid_argument("Q-table from agent " + std::to_string(s.data.agent_id) +
                                    ": agent id not in this deployment");
      }
      agents::QTable table = agents::FromWire(s.data, states_, actions_);
      if (table_writers_.KeyOf(s.info.publication) != s.data.agent_id) {
        Foreign("a Q-table", s.data.agent_id, s.info.publication);
        continue;
      }
      c.Table(static_cast<std::uint32_t>(s.data.agent_id), std::move(table));
    } catch (const std::invalid_argument& e) {
      ++rejected_;
      ctx_.log().warn("rejected {} [{} rejected]", e.what(), rejected_);
    }
  }
  TakePartials(c);
  for (auto& s : OwnStats(stats_.Take())) {
    if (!s.info.valid || !OfEpisode("episode statistics", s.data.agent_id, s.data.episode, episode))
      continue;
    try {
      if (s.data.agent_id < 1 || s.data.agent_id > static_cast<std::int32_t>(agents_)) {
        throw std::invalid_argument("episode statistics from agent " +
                                    std::to_string(s.data.agent_id) +
                                    ": agent id not in this deployment");
      }
      c.Statistics(static_cast<std::uint32_t>(s.data.agent_id), agents::FromWire(s.data),
                   s.data.unobserved_frames, s.data.remark);
    } catch (const std::invalid_argument& e) {
      ++rejected_;
      ctx_.log().warn("rejected {} [{} rejected]", e.what(), rejected_);
    }
  }
  for (std::uint32_t id : c.taking_part()) {
    // Only announced writers are watched for loss (OwnStats): one that never announced itself
    // is gone when none of the agent's own writers is alive (under shared memory the latched
    // announcement comes only with the writer's next sample).
    if (!stats_writers_.AnyAlive(static_cast<std::int32_t>(id)) && agent_writers_.Vanished(id)) {
      ctx_.log().warn(
          "agent {} is gone (its statistics writer lost liveliness before its announcement came)",
          id);
    }
    if (agent_writers_.Gone(id)) c.Gone(id);
  }
  const auto now = Clock::now();
  const EpisodeCollection::Phase collected = c.Update(now);
  switch (phase_.Collection(collected, c.stall().newest().has_value())) {
    case CoordinatorPhaseMachine::OnCollection::kFramesGone:
      ctx_.log().error(
          "{}", lines::FramesGone(episode, std::string(dds::kFrameSampledTopic.name),
                                  ctx_.config().runtime().frame_stall_timeout_s(), FrameWriters()));
      return;
    case CoordinatorPhaseMachine::OnCollection::kRecord:
      if (collected == EpisodeCollection::Phase::kStalled) {
        ctx_.log().warn("{}", lines::Stalled(episode, std::string(dds::kFrameSampledTopic.name),
                                             ctx_.config().runtime().frame_stall_timeout_s(),
                                             c.stall().newest(), FrameWriters()));
        WriteControl(episode, wire::EpisodePhase::kAbort);
      } else if (collected == EpisodeCollection::Phase::kTimedOut) {
        ctx_.log().warn(
            "{}", lines::CollectTimedOut(episode, ctx_.config().runtime().collect_timeout_s()));
      }
      RecordEpisode();
      return;
    case CoordinatorPhaseMachine::OnCollection::kWait:
      break;
  }
  if (now - last_log_ > 10s) {
    ctx_.log().info("{}", c.Waiting(now));
    last_log_ = now;
  }
  // Wake at the collection's deadline at the latest.
  const dds::Deadline until = dds::In(1s);
  waitset_.Wait(c.deadline() ? std::min(until, *c.deadline() + 1ms) : until);
}

void CoordinatorNode::TakePartials(EpisodeCollection& c) {
  if (!partials_) return;
  partial_writers_.Update(*partials_);
  for (auto& s : partials_->Take()) {
    if (!s.info.valid ||
        !OfEpisode("partial sum", s.data.first_source_id, s.data.episode, c.episode())) {
      continue;
    }
    try {
      agents::PartialSum p = agents::FromWire(s.data, *partial_kind_, states_, actions_, agents_);
      const auto own = partial_writers_.Labelled(agents::PartialSumLabel(p.source_ids));
      if (std::find(own.begin(), own.end(), s.info.publication) == own.end()) {
        Foreign("a partial sum", s.data.first_source_id, s.info.publication);
        continue;
      }
      c.Partial(std::move(p));
    } catch (const std::invalid_argument& e) {
      ++rejected_;
      ctx_.log().warn("rejected {} [{} rejected]", e.what(), rejected_);
    }
  }
}

void CoordinatorNode::RecordEpisode() {
  const std::uint32_t n = phase_.episode();
  const std::uint32_t episodes = ctx_.config().episode().episodes();
  const auto collected = Clock::now();
  std::vector<Contribution> contributions = collection_->Contributions();
  EpisodeCoordinator::Outcome out;
  if (!contributions.empty()) {
    out = coordinator_.FinishEpisode(n, std::move(contributions), collection_->Partials());
  }
  // Everyone's table, once: what is checkpointed (46 KB, not N copies to fsync) and published.
  if (coordinator_.strategy().SameForAll() && out.merged.size() > 1) out.merged.resize(1);
  const EpisodeRecord r = collection_->Record(
      coordinator_.EpisodeSeed(n), coordinator_.strategy().name(), out, phase_.interrupted());
  // (a stalled episode's one line said why every agent is absent)
  if (!phase_.stalled()) {
    for (std::size_t k = 0; k < r.absent_agent_ids.size(); ++k) {
      ctx_.log().warn("{}", lines::RecordedWithout(n, r.absent_agent_ids[k], r.absent_reasons[k]));
    }
    if (!r.absent_agent_ids.empty()) {
      ctx_.log().warn("episode {}: completed without agents {} (absent); merged over the other {}",
                      n, fmt::join(r.absent_agent_ids, ", "), r.agents.size());
    }
  }
  records_done_.push_back(r);
  const auto merged = Clock::now();
  if (!checkpoint_file_.empty()) {
    try {
      AppendCheckpoint(checkpoint_file_, run_, {r, out.merged});
    } catch (const std::exception& e) {
      ctx_.log().error("{} (episode {} is not checkpointed)", e.what(), n);
    }
  }
  const auto checkpointed = Clock::now();
  Publish(r, out.merged);
  const auto published = Clock::now();
  const double s = std::chrono::duration<double>(published - run_start_).count();
  auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
  ctx_.log().info(
      "episode {} of {}: arrival {}, mean distance {:.1f} mm{} ({:.1f} s, ~{:.1f} s left; "
      "score and merge {:.2f} ms, checkpoint {:.2f} ms, publish {:.2f} ms)",
      n, episodes, r.arrival_iteration ? std::to_string(*r.arrival_iteration) : "none",
      r.mean_goal_distance_mm,
      r.interrupted_attempts > 0
          ? fmt::format(", run again after {} interrupted attempt(s)", r.interrupted_attempts)
          : std::string(),
      s, s / (n - phase_.first() + 1) * (episodes - n), ms(merged - collected),
      ms(checkpointed - merged), ms(published - checkpointed));
  collection_.reset();
  phase_.Recorded();
}

std::string CoordinatorNode::FrameWriters() {
  frame_writers_.live.Update(frames_);
  std::vector<std::string> handles;
  for (dds_instance_handle_t h : frame_writers_.seen) {
    if (frame_writers_.live.Alive(h)) handles.push_back(lines::Hex(h));
  }
  if (handles.empty()) return "frame writer (none is matched)";
  return fmt::format("{} (the simulator or tracker, publication {})",
                     handles.size() == 1 ? "writer" : "writers", fmt::join(handles, ", "));
}

bool CoordinatorNode::SimulatorGone(std::string& node, std::string& writer) {
  if (frame_writers_.Gone(frames_)) {
    node = truth_ ? "tracker" : "simulator";
    writer = "frame";
    return true;
  }
  if (truth_ && truth_writers_.Gone(*truth_)) {
    node = "simulator";
    writer = "truth";
    return true;
  }
  return false;
}

void CoordinatorNode::Interrupted() {
  if (WaitForSimulator(phase_.episode())) {
    collection_.reset();
    phase_.SimulatorBack();
  } else if (!ctx_.StopRequested()) {
    phase_.SimulatorMissing();
  }
}

bool CoordinatorNode::WaitForSimulator(std::uint32_t episode) {
  const auto since = Clock::now();
  auto next_log = since + 10s;
  const double timeout_s = ctx_.config().runtime().start_timeout_s();
  const dds::Deadline deadline = InSeconds(timeout_s);
  while (!ctx_.StopRequested()) {
    // What the partial attempt left: its frames, and contributions (none should come: the
    // agents publish theirs on the final frame only); the agents' announcements are noted.
    frames_.Take();
    if (truth_) truth_->Take();
    tables_.Take();
    if (partials_) partials_->Take();
    OwnStats(stats_.Take());
    const bool truth_up = !truth_ || truth_writers_.AnyAlive(*truth_);
    if (frame_writers_.AnyAlive(frames_) && truth_up) {
      ctx_.log().info("episode {}: a simulator is back after {:.1f} s: episode {} runs again",
                      episode, std::chrono::duration<double>(Clock::now() - since).count(),
                      episode);
      return true;
    }
    const std::string topic(truth_up ? dds::kFrameSampledTopic.name : dds::kTruthTopic.name);
    if (dds::Clock::now() >= deadline) {
      ctx_.log().error("{}", lines::SimulatorNotBack(episode, timeout_s, topic));
      return false;
    }
    if (Clock::now() >= next_log) {
      ctx_.log().info("episode {}: still waiting for a simulator (no live writer of {})", episode,
                      topic);
      next_log += 10s;
    }
    waitset_.Wait(std::min(deadline, dds::In(1s)));
  }
  return false;
}
void CoordinatorNode::Publish(const EpisodeRecord& r, const std::vector<MergedTable>& merged) {
  // Every agent's reader receives every instance of the topic: N equal copies would move N^2
  // tables per episode (30 agents: 41 MB) and stall the writer on acknowledgements.
  const bool shared = coordinator_.strategy().SameForAll();
  for (const MergedTable& m : merged) {
    wire::MergedQTable w;
    w.target_agent_id =
        shared ? wire::kSharedMergeTarget : static_cast<std::int32_t>(m.target_agent_id);
    w.episode = r.episode;
    w.strategy = r.strategy;
    for (auto id : m.source_ids) w.source_ids.push_back(static_cast<std::int32_t>(id));
    w.weights = m.weights;
    w.n_states = static_cast<std::uint32_t>(m.values.rows());
    w.n_actions = static_cast<std::uint32_t>(m.values.cols());
    w.values.assign(m.values.data(), m.values.data() + m.values.size());
    merged_.Write(w);
    if (shared) break;  // the first is everyone's
  }
  wire::EpisodeRecord rec;
  rec.episode = r.episode;
  rec.arrived = r.arrival_iteration.has_value();
  rec.arrival_frame = r.arrival_iteration.value_or(0);
  rec.iterations = r.iterations;
  rec.mean_insect_goal_distance_mm = r.mean_goal_distance_mm;
  for (const auto& a : r.agents) {
    rec.live_agent_ids.push_back(static_cast<std::int32_t>(a.agent_id));
    rec.scores.push_back({static_cast<std::int32_t>(a.agent_id), a.score, a.weight});
  }
  for (auto id : r.absent_agent_ids) rec.absent_agent_ids.push_back(static_cast<std::int32_t>(id));
  rec.absent_reasons = r.absent_reasons;
  rec.strategy = r.strategy;
  rec.seed = r.seed;
  rec.interrupted_attempts = r.interrupted_attempts;
  records_.Write(rec);
}

std::uint32_t CoordinatorNode::ResumeOrStart() {
  if (checkpoint_file_.empty()) return 1;
  const std::uint32_t episodes = ctx_.config().episode().episodes();
  try {
    Checkpoint c = LoadCheckpoint(checkpoint_file_, run_,
                                  [&](const std::string& w) { ctx_.log().warn("{}", w); });
    const auto done = static_cast<std::uint32_t>(c.episodes.size());
    bool mid_run = false;
    if (done > 0 && done < episodes) {
      // Mid-run: an agent has statistics of an episode (their history reaches a new reader
      // shortly after it matched the agents' writers).
      dds::internal::PollUntil(
          [&] {
            for (const auto& s : OwnStats(stats_.Read())) {
              mid_run |= s.info.valid && s.data.episode >= 1;
            }
            return mid_run;
          },
          dds::In(2s), 20ms);
    }
    if (mid_run) {
      for (auto& e : c.episodes) records_done_.push_back(e.record);
      last_merged_ = c.episodes.back().merged;
      ctx_.log().info("resuming from checkpoint {} after episode {} of {}",
                      checkpoint_file_.string(), done, episodes);
      Publish(records_done_.back(), last_merged_);  // again: the old writer's copies are gone
      return done + 1;
    }
    if (done > 0) {
      ctx_.log().info("checkpoint {} ({} of {} episodes) not resumed: {}; a new run starts",
                      checkpoint_file_.string(), done, episodes,
                      done >= episodes ? "that run is complete" : "no agent is past episode 0");
    }
    ResetCheckpoint(checkpoint_file_);
  } catch (const std::exception& e) {
    ctx_.log().error("{} (running without a checkpoint)", e.what());
    checkpoint_file_.clear();
  }
  return 1;
}

int CoordinatorNode::End() {
  const std::uint32_t episodes = ctx_.config().episode().episodes();
  WriteControl(episodes, wire::EpisodePhase::kEnd);
  const auto prov = coordinator::Provenance::Of(ctx_.loaded_config().file.string(),
                                                ctx_.config().run().seed(), {});
  if (!out_dir_.empty())
    coordinator::WriteEpisodeCsv(out_dir_ + "/episodes.csv", prov, records_done_);
  if (flags_.json) {
    std::cout << coordinator::EpisodesJson(prov, records_done_) << std::endl;
  } else if (ctx_.log().should_log(spdlog::level::info)) {  // not with --quiet
    std::cout << "BRIDS distributed run: " << prov.config_file << ", seed " << prov.seed
              << ", strategy " << coordinator_.strategy().name() << ", " << agents_ << " agents, "
              << episodes << " episodes x " << ctx_.config().episode().iterations()
              << " iterations\n";
    coordinator::PrintEpisodeTable(std::cout, records_done_, ctx_.config().episode().iterations());
    if (phase_.aborted_attempts() > 0) {
      std::cout << phase_.aborted_attempts() << " aborted attempt(s) discarded and run again\n";
    }
    if (!out_dir_.empty()) std::cout << "wrote " << out_dir_ << "/episodes.csv\n";
    std::cout.flush();
  }
  return 0;
}

}  // namespace brids::coordinator
