#include "simulator/node/simulator_node.hpp"

#include <spdlog/fmt/fmt.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "idl/core/random_stream.hpp"
#include "idl/dds/frame_poses.hpp"
#include "idl/dds/sample_checks.hpp"

namespace brids::sim {

using namespace std::chrono_literals;

namespace {

bool RealTime(const config::Config& c) { return c.runtime().mode() == config::Runtime::REAL_TIME; }

// The world this node simulates: in REAL_TIME a step lasts frame_period_s of simulated time,
// so a robot moves at its real wheel-speed limit on the wall clock.
config::World WorldOf(const config::Config& c) {
  config::World w = c.world();
  if (RealTime(c)) w.set_iteration_period_s(c.runtime().frame_period_s());
  return w;
}

std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}
}  // namespace

void SimulatorNode::AddFlags(CLI::App& app, Flags& flags) {
  app.add_flag("--world-only", flags.world_only,
               "REAL_TIME: take every robot's pose from its emulator (brids/robot_truth) and "
               "simulate the beetle only (the emulated real deployment)");
}

SimulatorNode::SimulatorNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      real_time_(RealTime(ctx.config())),
      sim_(WorldOf(ctx.config()), ctx.config().episode().agents()),
      agents_(ctx.config().episode().agents()),
      iterations_(ctx.config().episode().iterations()),
      action_count_(ctx.config().learning().actions().include_stay() ? 9 : 8),
      control_(ctx.MakeReader(dds::kEpisodeTopic)),
      live_actions_(1, static_cast<std::int32_t>(agents_)),
      action_filter_(live_actions_.FilterFor<wire::Action, &brids_wire_Action::agent_id>()),
      // Lockstep: only each agent's own writer (REAL_TIME: exclusive ownership arbitrates).
      actions_(real_time_ ? ctx.MakeReader(dds::kActionTopic)
                          : dds::Reader<wire::Action>(ctx.participant(), dds::kActionTopic,
                                                      ctx.qos_options(), &action_filter_)),
      in_the_loop_(ctx.config().perception().in_the_loop()),
      poses_(ctx.MakeQueuedWriter(in_the_loop_ ? dds::kTruthTopic : dds::kPoseTopic)),
      world_only_(flags.world_only),
      emulated_(agents_),
      estop_(ctx, "every simulated robot"),
      waitset_(ctx.MakeWaitSet()),
      delivery_(ctx, !real_time_ && ctx.config().runtime().delivery() == config::Runtime::LISTENER),
      phase_([this](const std::string& transition) { ctx_.log().debug("{}", transition); }),
      tally_(EpisodeTally::FromConfig(ctx.config())),
      commands_(agents_),
      acted_(agents_, false),
      has_action_(agents_, false),
      taking_part_(agents_, true),
      gone_(agents_, false),
      action_writer_(agents_, 0),
      dead_at_start_(agents_) {
  waitset_.AttachData(control_);
  if (delivery_.listening()) {
    delivery_.AttachTo(waitset_);  // the actions come to ActionStep in the listener
  } else {
    waitset_.AttachData(actions_);
  }
  estop_.AttachTo(waitset_);
  if (!real_time_) waitset_.AttachStatus(actions_);  // a dead agent's writer wakes it
  if (in_the_loop_) {
    tracker_frames_.emplace(ctx.MakeReader(dds::kFrameTopic));
    waitset_.AttachData(*tracker_frames_);
  } else {
    frames_.emplace(ctx);
  }
  if (delivery_.listening() &&
      (!poses_.NeverThrottles() || (frames_ && !frames_->NeverThrottles()))) {
    throw std::logic_error(
        "brids/pose, brids/frame, brids/frame_sampled: a listener writes them, their writers must "
        "keep last");
  }
  if (world_only_) {
    if (!real_time_) {
      throw config::ConfigError(
          "--world-only: needs runtime.mode REAL_TIME (the emulated robots move on their own "
          "clock)");
    }
    robot_truth_.emplace(ctx.MakeReader(dds::kRobotTruthTopic));
  }
}

SimulatorNode::~SimulatorNode() { delivery_.Stop(); }

void SimulatorNode::TakeRobotTruth() {
  if (!robot_truth_) return;
  for (auto& s : robot_truth_->Take()) {
    const wire::Pose& p = s.data;
    const bool known = p.entity_id >= 1 && p.entity_id <= static_cast<std::int32_t>(agents_);
    if (!s.info.valid) {
      // Its emulator's writer is gone (liveliness lost) or disposed the pose: the robot is no
      // longer where its last pose says (a frozen pose would drive the bridge blind), so its
      // pose is not published until its emulator writes again: the tracker shows it LOST.
      if (known && emulated_[static_cast<std::size_t>(p.entity_id - 1)]) {
        emulated_[static_cast<std::size_t>(p.entity_id - 1)].reset();
        ctx_.log().warn(
            "robot {}: its emulator left brids/robot_truth, so its pose is no longer published "
            "(lost) until the emulator writes again",
            p.entity_id);
      }
      continue;
    }
    std::string why = known
                          ? dds::PoseProblem(p, ctx_.config().world(), agents_)
                          : "robot id not in this deployment (1.." + std::to_string(agents_) + ")";
    if (!why.empty()) {
      ++rejected_truth_;
      ctx_.log().warn("rejected emulated pose of robot {} on brids/robot_truth: {} [{} rejected]",
                      p.entity_id, why, rejected_truth_);
      continue;
    }
    emulated_[static_cast<std::size_t>(p.entity_id - 1)] = Pose2{{p.x_mm, p.y_mm}, p.theta_rad};
  }
}

void SimulatorNode::ApplyRobotTruth() {
  if (!world_only_) return;
  TakeRobotTruth();
  for (std::size_t i = 0; i < agents_; ++i) {
    if (emulated_[i]) sim_.SetRobotPose(i, *emulated_[i]);
  }
}

bool SimulatorNode::AwaitRobotTruth() {
  auto next_report = dds::Clock::now() + 5s;
  while (!ctx_.StopRequested()) {
    TakeRobotTruth();
    std::string missing;
    for (std::size_t i = 0; i < agents_; ++i) {
      if (!emulated_[i]) missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
    }
    if (missing.empty()) return true;
    if (dds::Clock::now() >= next_report) {
      ctx_.log().warn("world-only: still waiting for the emulated poses of robots {} on {}",
                      missing, dds::kRobotTruthTopic.name);
      next_report = dds::Clock::now() + 5s;
    }
    robot_truth_->WaitForData(dds::In(100ms));
  }
  return false;
}

void SimulatorNode::StartEpisode(std::uint32_t episode, std::uint64_t seed, bool own,
                                 const std::vector<std::int32_t>& agent_ids,
                                 std::int64_t start_stamp_ns) {
  phase_.Start(episode, own,
               own ? "started by the simulator: no coordinator" : "brids/episode START");
  final_frame_.reset();
  live_actions_.Update(actions_);
  std::string out;
  for (std::size_t i = 0; i < agents_; ++i) {
    const auto id = static_cast<std::int32_t>(i + 1);
    taking_part_[i] =
        agent_ids.empty() || std::find(agent_ids.begin(), agent_ids.end(), id) != agent_ids.end();
    gone_[i] = false;
    // A listed agent whose last writer died comes back as a new process (a new writer).
    if (action_writer_[i] != 0 && !live_actions_.Alive(action_writer_[i])) action_writer_[i] = 0;
    dead_at_start_[i].clear();
    for (dds_instance_handle_t h : WritersOf(i)) {
      if (!live_actions_.Alive(h)) dead_at_start_[i].insert(h);
    }
    if (!taking_part_[i]) out += (out.empty() ? "" : ", ") + std::to_string(id);
  }
  if (!out.empty())
    ctx_.log().warn("episode {}: without agents {} (not taking part)", episode, out);
  sim_.Reset(seed);
  ApplyRobotTruth();  // world-only: the robots are where their emulators are
  frame_ = 0;
  tally_.Reset(EpisodeStartS(dds::ClockSeconds(), dds::StampNowNs(), start_stamp_ns, started_ns_));
  std::fill(acted_.begin(), acted_.end(), false);
  std::fill(has_action_.begin(), has_action_.end(), false);
  for (RobotCommand& c : commands_) c = {.hold = true};  // no action yet: hold still
  stepped_ = stepped_in_listener_ = 0;
  if (own) {
    ctx_.log().info("episode {} starts (seed {}, started by the simulator: no coordinator)",
                    episode, seed);
  } else {
    ctx_.log().info("episode {} starts (seed {})", episode, seed);
  }
  WaitForAgentReaders();
  PublishFrame();
}

void SimulatorNode::WaitForAgentReaders() {
  // In lockstep the coordinator starts a run once it sees every agent's writers; this node's
  // endpoints may not have matched the agents' yet, and a volatile sample written before a
  // match never arrives (the frame would only be repeated a second later). So the run's first
  // frame waits for the agents' action writers and frame readers (and the coordinator's
  // brids/frame_sampled reader); the agents read no brids/pose (a frame carries its poses),
  // runtime.observers may. A free run keeps its clock whoever is there: it waits for
  // runtime.observers only.
  if (awaited_readers_ || in_the_loop_) return;
  awaited_readers_ = true;
  const std::uint32_t agents = real_time_ ? 0 : agents_;
  if (!real_time_) AwaitOwnActionWriters();
  ctx_.AwaitReaders(poses_, 0);
  frames_->AwaitReaders(agents, phase_.own() || real_time_ ? 0 : 1);  // the coordinator's
}

void SimulatorNode::StopEpisode(const std::string& why) {
  if (!phase_.Abort(phase_.episode(), why)) return;
  ctx_.log().info("episode {} aborted at frame {} ({})", phase_.episode(), frame_, why);
}

bool SimulatorNode::HandleControl() {
  bool started = false;
  for (auto& s : control_.Take()) {
    if (!s.info.valid) continue;
    const wire::EpisodeControl& c = s.data;
    if (c.phase == wire::EpisodePhase::kStart && phase_.TakesStart(c.episode)) {
      StartEpisode(c.episode, c.seed, false, c.agent_ids, c.stamp_ns);
      started = true;
    } else if (c.phase == wire::EpisodePhase::kAbort && c.episode == phase_.episode()) {
      StopEpisode("brids/episode ABORT");
    }
  }
  return started;
}

bool SimulatorNode::HandleOperator(const std::vector<wire::OperatorCommand>& commands) {
  const bool coordinator = control_.Matched().current > 0;
  bool started = false;
  for (const wire::OperatorCommand& c : commands) {
    if (coordinator) continue;  // the coordinator runs the episodes
    const std::uint32_t next = phase_.episode() + 1;
    if (c.command == wire::OperatorCommandKind::kStartEpisode) {
      if (phase_.running()) {
        ctx_.log().warn("operator {}: START_EPISODE while episode {} runs: ignored", c.source_id,
                        phase_.episode());
        continue;
      }
      StartEpisode(next, EpisodeSeed(ctx_.config().run().seed(), next), true);
      started = true;
    } else if (c.command == wire::OperatorCommandKind::kAbortEpisode) {
      StopEpisode("operator ABORT_EPISODE");
    }
  }
  if (!coordinator && !phase_.running() && !started && ctx_.config().runtime().auto_start()) {
    const std::uint32_t next = phase_.episode() + 1;
    StartEpisode(next, EpisodeSeed(ctx_.config().run().seed(), next), true);
    started = true;
  }
  return started;
}

void SimulatorNode::PublishFrame() {
  const WorldState& w = sim_.state();
  const std::int64_t stamp = dds::StampNowNs();
  // With no reader of the poses matched (a lockstep run: the agents take the poses the frame
  // carries) they are not written: a volatile sample reaches no later reader, and writing them
  // cost the simulator's receive thread 3-4 us a frame at 3 agents (tests/bench/README.md).
  const bool pose_readers = poses_.Matched().current > 0;
  wire::Frame f;  // carries the poses written for it (wire schema 9)
  for (std::size_t i = 0; i < w.robots.size(); ++i) {
    if (world_only_ && !emulated_[i]) continue;  // its emulator left: lost, not frozen
    wire::Pose p;
    p.entity_id = static_cast<std::int32_t>(i + 1);
    p.kind = wire::EntityKind::kRobot;
    p.x_mm = w.robots[i].position.x();
    p.y_mm = w.robots[i].position.y();
    p.theta_rad = w.robots[i].theta;
    p.episode = phase_.episode();
    p.frame = frame_;
    p.stamp_ns = stamp;
    p.source = wire::PoseSource::kSim;
    if (pose_readers) poses_.Write(p);
    dds::CarryPose(f, p);
  }
  wire::Pose insect;
  insect.entity_id = wire::kInsectEntityId;
  insect.kind = wire::EntityKind::kInsect;
  insect.x_mm = w.insect.position.x();
  insect.y_mm = w.insect.position.y();
  insect.theta_rad = w.insect.theta;
  insect.episode = phase_.episode();
  insect.frame = frame_;
  insect.stamp_ns = stamp;
  if (pose_readers) poses_.Write(insect);
  dds::CarryPose(f, insect);
  if (pose_readers) poses_.Flush();  // before the frame, as a frame has always come after its poses
  if (in_the_loop_) return;          // the tracker writes the frame

  const FrameOutcome outcome = tally_.Outcome();
  f.episode = phase_.episode();
  f.number = frame_;
  f.stamp_ns = stamp;
  f.terminated = outcome.terminated;
  f.truncated = outcome.truncated;
  f.arrival_frame = outcome.arrival_frame;
  f.mean_insect_goal_distance_mm = outcome.mean_insect_goal_distance_mm;
  frames_->Write(f);  // (sent at once: MakeWriter)
  if (f.terminated || f.truncated) {
    phase_.Ended(frame_);
    final_frame_ = f;
    ctx_.log().info("episode {} ends at frame {} (arrival {}, mean distance {:.1f} mm)",
                    phase_.episode(), frame_, f.arrival_frame, f.mean_insect_goal_distance_mm);
    if (delivery_.listening()) {
      ctx_.log().info("episode {}: {} of {} frames stepped in the listener (thread {})",
                      phase_.episode(), stepped_in_listener_, stepped_,
                      delivery_.listener_thread());
    }
  }
}

void SimulatorNode::CheckTrackerEnd() {
  if (!tracker_frames_) return;
  for (auto& s : tracker_frames_->Take()) {
    const wire::Frame& f = s.data;
    if (!s.info.valid || !phase_.running() || f.episode != phase_.episode()) continue;
    if (!real_time_ && f.number != frame_) continue;  // free run: the tracker may lag a frame
    if (f.terminated || f.truncated) {
      phase_.Ended(frame_);
      ctx_.log().info("episode {} ends at tracked frame {} (arrival {}, mean distance {:.1f} mm)",
                      phase_.episode(), frame_, f.arrival_frame, f.mean_insect_goal_distance_mm);
    }
  }
}

std::string SimulatorNode::ActionProblem(const wire::Action& a) const {
  if (a.agent_id < 1 || a.agent_id > static_cast<std::int32_t>(agents_)) {
    return "agent id not in this deployment (1.." + std::to_string(agents_) + ")";
  }
  if (a.action_index < -1 || a.action_index >= static_cast<std::int32_t>(action_count_)) {
    return "action index " + std::to_string(a.action_index) + " out of range";
  }
  if (!std::isfinite(a.target_x_mm) || !std::isfinite(a.target_y_mm)) return "non-finite target";
  return {};
}

void SimulatorNode::CollectActions() {
  if (!real_time_) {
    live_actions_.Update(actions_);  // writers matched since: known before their samples count
    ScreenRefused();
  }
  const std::uint32_t episode = phase_.episode();
  for (auto& s : actions_.Take()) {
    if (!s.info.valid) continue;
    const wire::Action& a = s.data;
    auto reject = [&](const std::string& why) {
      ++rejected_;
      ctx_.log().warn("rejected action from agent {} (episode {}, frame {}): {} [{} rejected]",
                      a.agent_id, a.episode, a.frame, why, rejected_);
    };
    if (const std::string why = ActionProblem(a); !why.empty()) {
      reject(why);
      continue;
    }
    if (real_time_) {
      // Free run: the last action of this episode (or of none: episode 0) per robot.
      if (a.episode > episode) {
        reject("for an episode not yet started");
        continue;
      }
      if (!phase_.running() || (a.episode != episode && a.episode != 0)) continue;  // stale
    } else if (a.episode != episode || a.frame != frame_ || !phase_.running()) {
      if (a.episode > episode || (a.episode == episode && a.frame > frame_)) {
        reject("for a frame not yet published");
      }
      continue;  // an older frame's action: already applied
    }
    const auto i = static_cast<std::size_t>(a.agent_id - 1);
    // Only the agent's own writer counts for its liveness (teleop's, in real time, does not).
    if (live_actions_.Owns(s.info.publication, a.agent_id)) {
      action_writer_[i] = s.info.publication;
    }
    if (gone_[i]) {
      gone_[i] = false;
      ctx_.log().info("episode {} frame {}: agent {} acts again", phase_.episode(), frame_,
                      a.agent_id);
    }
    commands_[i] = {Vec2(a.target_x_mm, a.target_y_mm), false,
                    a.actuators.odor_pump_1 || a.actuators.odor_pump_2};
    acted_[i] = true;
    has_action_[i] = true;
  }
}

void SimulatorNode::ScreenRefused() {
  std::uint64_t dropped = 0;
  bool republish = false;
  for (const auto& r : live_actions_.TakeRefused<wire::Action>(&dropped)) {
    const wire::Action& a = r.data;
    if (const std::string why = ActionProblem(a); !why.empty()) {
      ++rejected_;
      ctx_.log().warn("rejected action from agent {} (episode {}, frame {}): {} [{} rejected]",
                      a.agent_id, a.episode, a.frame, why, rejected_);
      continue;
    }
    if (live_actions_.Owns(r.publication, a.agent_id)) {
      // The agent's own writer, refused only because its sample came before this node had
      // seen the writer: the agent writes its action again when the frame comes again.
      republish =
          republish || (phase_.running() && a.episode == phase_.episode() && a.frame == frame_);
      continue;
    }
    ++foreign_;
    if (foreign_writers_.insert(r.publication).second || foreign_ % 100 == 0) {
      ctx_.log().warn(
          "ignored action for agent {} (episode {}, frame {}) from a writer that is not agent "
          "{}'s own (publication {:#x}): only the agent's labelled writer acts for it and counts "
          "for its liveness [{} ignored]",
          a.agent_id, a.episode, a.frame, a.agent_id, r.publication, foreign_);
    }
  }
  if (dropped > 0) {
    foreign_ += dropped;
    ctx_.log().warn("{} more refused actions not looked at (a flood) [{} ignored]", dropped,
                    foreign_);
  }
  if (republish) {
    ctx_.log().info(
        "episode {} frame {}: an agent's action came before its writer was known: "
        "frame published again",
        phase_.episode(), frame_);
    PublishFrame();
  }
}

void SimulatorNode::AwaitOwnActionWriters() {
  std::string missing;
  const bool all = dds::internal::PollUntil(
      [&] {
        if (ctx_.StopRequested()) return true;
        live_actions_.Update(actions_);
        missing.clear();
        for (std::size_t i = 0; i < agents_; ++i) {
          if (taking_part_[i] && !live_actions_.AnyAlive(static_cast<std::int32_t>(i + 1))) {
            missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
          }
        }
        return missing.empty();
      },
      dds::In(10s), 5ms);
  if (!all) {
    ctx_.log().warn(
        "{}: no action writer of their own for agents {} yet (other writers do not "
        "count); going on",
        dds::kActionTopic.name, missing);
  }
}

void SimulatorNode::CheckGone() {
  live_actions_.Update(actions_);
  if (!phase_.running()) return;
  for (std::size_t i = 0; i < agents_; ++i) {
    if (!taking_part_[i] || gone_[i]) continue;
    const bool never = action_writer_[i] == 0;
    if (never ? !DiedBeforeActing(i) : live_actions_.Alive(action_writer_[i])) continue;
    gone_[i] = true;
    if (never) {
      ctx_.log().warn(
          "episode {} frame {}: agent {} is gone (its action writer lost liveliness before it "
          "acted): stepping without it, its robot holds still",
          phase_.episode(), frame_, i + 1);
    } else {
      ctx_.log().warn(
          "episode {} frame {}: agent {} is gone (its action writer lost liveliness): stepping "
          "without it, its robot holds still",
          phase_.episode(), frame_, i + 1);
    }
  }
}

std::vector<dds_instance_handle_t> SimulatorNode::WritersOf(std::size_t i) const {
  return live_actions_.WritersOf(static_cast<std::int32_t>(i + 1));
}

bool SimulatorNode::DiedBeforeActing(std::size_t i) const {
  // Its writers (by their label, dds::AgentsLabel: the agent process's brids/action writer
  // names its learners) but those already dead when the episode started (a restarted agent's old
  // process).
  bool any = false;
  for (dds_instance_handle_t h : WritersOf(i)) {
    if (dead_at_start_[i].count(h) != 0) continue;
    if (live_actions_.Alive(h)) return false;
    any = true;
  }
  return any;  // none matched yet (a late joiner): waited for
}

bool SimulatorNode::AllActed() const {
  for (std::size_t i = 0; i < agents_; ++i) {
    if (!acted_[i] && taking_part_[i] && !gone_[i]) return false;
  }
  return true;
}

void SimulatorNode::StepFrame() {
  // Lockstep: a robot without an action this frame is out of the episode and holds still.
  // Real time: the last action of this episode applies until the robot arrives; a robot
  // without one holds still. (The bridge's watchdog, which stops a real robot that gets no
  // fresh command, is not modelled here.)
  for (std::size_t i = 0; i < agents_; ++i) {
    const bool driven = acted_[i] || (real_time_ && has_action_[i]);
    if (!driven) commands_[i] = {.hold = true};
  }
  if (world_only_) {
    // The emulators moved the robots (the bridge drives them): the beetle steps around them.
    ApplyRobotTruth();
    for (RobotCommand& c : commands_) c.hold = true;
  }
  if (estop_.engaged()) {
    // Motors and pumps off, as the bridge does; the actions stay for when it is cleared.
    // (Real time only: lockstep does not step a frame while it is latched.)
    sim_.Step(std::vector<RobotCommand>(commands_.size(), RobotCommand{.hold = true}));
  } else {
    sim_.Step(commands_);
  }
  ++frame_;
  tally_.Record(frame_, sim_.state().insect.position);
  std::fill(acted_.begin(), acted_.end(), false);
  ++stepped_;
  if (dds::StepDelivery::OnReceiveThread()) ++stepped_in_listener_;
  PublishFrame();
}

int SimulatorNode::Run() { return real_time_ ? RunFree() : RunLockstep(); }

int SimulatorNode::RunFree() {
  const auto period = Seconds(ctx_.config().runtime().frame_period_s());
  const double timeout_s = ctx_.config().runtime().episode_timeout_s();
  if (world_only_) {
    ctx_.log().info("world-only: robots 1..{} from their emulators on {}", agents_,
                    dds::kRobotTruthTopic.name);
    if (!AwaitRobotTruth()) return 0;
  }
  ctx_.log().info(
      "simulator ready (free run, a frame every {:.3f} s): {} robots{}, at most {} iterations{}",
      ctx_.config().runtime().frame_period_s(), agents_, world_only_ ? " (emulated)" : "",
      iterations_,
      timeout_s > 0 ? fmt::format(" or {:.1f} s per episode", timeout_s) : std::string());
  // With auto_start, give a coordinator a moment to be discovered before starting alone.
  if (ctx_.config().runtime().auto_start()) control_.WaitForWriters(1, dds::In(1s));
  dds::Deadline next = dds::Clock::now() + period;
  std::uint64_t overruns = 0;
  while (!ctx_.StopRequested()) {
    waitset_.Wait(phase_.running() ? next : dds::In(1s));
    const auto commands = estop_.Update();
    bool started = HandleControl();
    started |= HandleOperator(commands);
    CollectActions();
    CheckTrackerEnd();
    if (started) next = dds::Clock::now() + period;
    if (!phase_.running()) continue;
    const auto now = dds::Clock::now();
    if (now < next) continue;
    tally_.Tick(dds::ClockSeconds());  // runtime.episode_timeout_s
    StepFrame();
    next += period;
    if (next < now) {  // fell behind by more than a frame: keep the period, skip the backlog
      if (++overruns % 100 == 1) {
        ctx_.log().warn("frame {} late by more than one period ({} late frames)", frame_, overruns);
      }
      next = now + period;
    }
  }
  return 0;
}

int SimulatorNode::RunLockstep() {
  ctx_.log().info("simulator ready: {} robots, {} iterations per episode", agents_, iterations_);
  last_progress_ = last_publish_ = std::chrono::steady_clock::now();
  delivery_.Listen(actions_, [this] { ActionStep(); });
  while (!ctx_.StopRequested()) {
    waitset_.Wait(dds::In(1s));
    const auto lock = delivery_.Lock();
    delivery_.TakeHandOff();
    estop_.Update();  // (operator commands start no episode in lockstep: the coordinator does)
    if (HandleControl()) last_progress_ = last_publish_ = std::chrono::steady_clock::now();
    ActionStep();  // between episodes too: bad samples are reported as they arrive
    const auto now = std::chrono::steady_clock::now();
    if (!phase_.running()) {
      if (final_frame_ && frames_ && now - last_publish_ > 1s) {
        frames_->Write(*final_frame_);  // for a coordinator that restarted
        last_publish_ = now;
      }
      continue;
    }
    if (AllActed()) continue;  // stepped, or held under the e-stop
    if (now - last_publish_ > 1s) {
      // An agent that matched after the frame was written (a late joiner) never got it:
      // publish it again; agents ignore a frame they have already handled.
      PublishFrame();
      last_publish_ = now;
    }
    if (now - last_progress_ > 5s) {
      std::string missing;
      for (std::size_t i = 0; i < acted_.size(); ++i) {
        if (!acted_[i] && taking_part_[i] && !gone_[i])
          missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
      }
      ctx_.log().warn("episode {} frame {}: still waiting for agents {}", phase_.episode(), frame_,
                      missing);
      last_progress_ = now;
    }
  }
  delivery_.Stop();
  return delivery_.failed() ? 1 : 0;
}

void SimulatorNode::ActionStep() {
  CollectActions();
  CheckTrackerEnd();
  CheckGone();
  if (!phase_.running() || !AllActed()) return;
  // Lockstep pauses under the e-stop: the frame is not stepped, so no learner learns from
  // a frame in which its robot was held. Its actions are kept for the clear.
  switch (phase_.AllActed(estop_.engaged(), frame_)) {
    case SimulatorPhaseMachine::OnAllActed::kPause:
      ctx_.log().warn("e-stop latched: episode {} paused at frame {}", phase_.episode(), frame_);
      break;
    case SimulatorPhaseMachine::OnAllActed::kHold:
      break;
    case SimulatorPhaseMachine::OnAllActed::kResumeStep:
      ctx_.log().info("e-stop cleared: episode {} resumes at frame {}", phase_.episode(), frame_);
      [[fallthrough]];
    case SimulatorPhaseMachine::OnAllActed::kStep:
      StepFrame();
      last_progress_ = last_publish_ = std::chrono::steady_clock::now();
      break;
  }
}

}  // namespace brids::sim
