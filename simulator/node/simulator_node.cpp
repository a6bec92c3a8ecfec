#include "simulator/node/simulator_node.hpp"

#include <chrono>
#include <cmath>

namespace brids::sim {

using namespace std::chrono_literals;

namespace {
std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

SimulatorNode::SimulatorNode(dds::NodeContext& ctx)
    : ctx_(ctx),
      sim_(ctx.config().world(), ctx.config().episode().agents()),
      agents_(ctx.config().episode().agents()),
      iterations_(ctx.config().episode().iterations()),
      end_on_arrival_(ctx.config().episode().end_on_arrival()),
      action_count_(ctx.config().learning().actions().include_stay() ? 9 : 8),
      control_(ctx.MakeReader(dds::kEpisodeTopic)),
      actions_(ctx.MakeReader(dds::kActionTopic)),
      in_the_loop_(ctx.config().perception().in_the_loop()),
      poses_(ctx.MakeWriter(in_the_loop_ ? dds::kTruthTopic : dds::kPoseTopic)),
      waitset_(ctx.MakeWaitSet()),
      tally_(ctx.config().world(), iterations_, end_on_arrival_),
      commands_(agents_),
      acted_(agents_, false) {
  waitset_.AttachData(control_);
  waitset_.AttachData(actions_);
  if (in_the_loop_) {
    tracker_frames_.emplace(ctx.MakeReader(dds::kFrameTopic));
    waitset_.AttachData(*tracker_frames_);
  } else {
    frames_.emplace(ctx.MakeWriter(dds::kFrameTopic));
  }
}

void SimulatorNode::StartEpisode(const wire::EpisodeControl& c) {
  episode_ = c.episode;
  sim_.Reset(c.seed);
  running_ = true;
  frame_ = 0;
  tally_.Reset();
  std::fill(acted_.begin(), acted_.end(), false);
  ctx_.log().info("episode {} starts (seed {})", episode_, c.seed);
  PublishFrame();
}

void SimulatorNode::PublishFrame() {
  const WorldState& w = sim_.state();
  const std::int64_t stamp = NowNs();
  for (std::size_t i = 0; i < w.robots.size(); ++i) {
    wire::Pose p;
    p.entity_id = static_cast<std::int32_t>(i + 1);
    p.kind = wire::EntityKind::kRobot;
    p.x_mm = w.robots[i].position.x();
    p.y_mm = w.robots[i].position.y();
    p.theta_rad = w.robots[i].theta;
    p.episode = episode_;
    p.frame = frame_;
    p.stamp_ns = stamp;
    p.source = wire::PoseSource::kSim;
    poses_.Write(p);
  }
  wire::Pose insect;
  insect.entity_id = wire::kInsectEntityId;
  insect.kind = wire::EntityKind::kInsect;
  insect.x_mm = w.insect.position.x();
  insect.y_mm = w.insect.position.y();
  insect.theta_rad = w.insect.theta;
  insect.episode = episode_;
  insect.frame = frame_;
  insect.stamp_ns = stamp;
  poses_.Write(insect);
  if (in_the_loop_) return;  // the tracker writes the frame

  const FrameOutcome outcome = tally_.Outcome();
  wire::Frame f;
  f.episode = episode_;
  f.number = frame_;
  f.stamp_ns = stamp;
  f.entity_count = static_cast<std::uint32_t>(w.robots.size() + 1);
  f.terminated = outcome.terminated;
  f.truncated = outcome.truncated;
  f.arrival_frame = outcome.arrival_frame;
  f.mean_insect_goal_distance_mm = outcome.mean_insect_goal_distance_mm;
  frames_->Write(f);
  if (f.terminated || f.truncated) {
    running_ = false;
    ctx_.log().info("episode {} ends at frame {} (arrival {}, mean distance {:.1f} mm)", episode_,
                    frame_, f.arrival_frame, f.mean_insect_goal_distance_mm);
  }
}

void SimulatorNode::CheckTrackerEnd() {
  if (!tracker_frames_) return;
  for (auto& s : tracker_frames_->Take()) {
    const wire::Frame& f = s.data;
    if (!s.info.valid || !running_ || f.episode != episode_ || f.number != frame_) continue;
    if (f.terminated || f.truncated) {
      running_ = false;
      ctx_.log().info("episode {} ends at tracked frame {} (arrival {}, mean distance {:.1f} mm)",
                      episode_, frame_, f.arrival_frame, f.mean_insect_goal_distance_mm);
    }
  }
}

void SimulatorNode::CollectActions() {
  for (auto& s : actions_.Take()) {
    if (!s.info.valid) continue;
    const wire::Action& a = s.data;
    auto reject = [&](const std::string& why) {
      ++rejected_;
      ctx_.log().warn("rejected action from agent {} (episode {}, frame {}): {} [{} rejected]",
                      a.agent_id, a.episode, a.frame, why, rejected_);
    };
    if (a.agent_id < 1 || a.agent_id > static_cast<std::int32_t>(agents_)) {
      reject("agent id not in this deployment (1.." + std::to_string(agents_) + ")");
      continue;
    }
    if (a.action_index < -1 || a.action_index >= static_cast<std::int32_t>(action_count_)) {
      reject("action index " + std::to_string(a.action_index) + " out of range");
      continue;
    }
    if (!std::isfinite(a.target_x_mm) || !std::isfinite(a.target_y_mm)) {
      reject("non-finite target");
      continue;
    }
    if (a.episode != episode_ || a.frame != frame_ || !running_) {
      if (a.episode > episode_ || (a.episode == episode_ && a.frame > frame_)) {
        reject("for a frame not yet published");
      }
      continue;  // an older frame's action: already applied
    }
    const auto i = static_cast<std::size_t>(a.agent_id - 1);
    commands_[i] = {Vec2(a.target_x_mm, a.target_y_mm), false, a.actuators.odor_pump_1 || a.actuators.odor_pump_2};
    acted_[i] = true;
  }
}

bool SimulatorNode::AllActed() const {
  return std::all_of(acted_.begin(), acted_.end(), [](bool b) { return b; });
}

void SimulatorNode::StepFrame() {
  sim_.Step(commands_);
  ++frame_;
  tally_.Record(frame_, sim_.state().insect.position);
  std::fill(acted_.begin(), acted_.end(), false);
  PublishFrame();
}

int SimulatorNode::Run() {
  ctx_.log().info("simulator ready: {} robots, {} iterations per episode", agents_, iterations_);
  auto last_progress = std::chrono::steady_clock::now();
  auto last_publish = last_progress;
  while (!ctx_.StopRequested()) {
    waitset_.Wait(dds::In(1s));
    for (auto& s : control_.Take()) {
      if (!s.info.valid) continue;
      if (s.data.phase == wire::EpisodePhase::kStart && s.data.episode > episode_) {
        StartEpisode(s.data);
        last_progress = last_publish = std::chrono::steady_clock::now();
      }
    }
    CollectActions();  // between episodes too: bad samples are reported as they arrive
    CheckTrackerEnd();
    if (!running_) continue;
    if (AllActed()) {
      StepFrame();
      last_progress = std::chrono::steady_clock::now();
      last_publish = last_progress;
    } else if (std::chrono::steady_clock::now() - last_publish > 1s) {
      // An agent that matched after the frame was written (a late joiner) never got it:
      // publish it again; agents ignore a frame they have already handled.
      PublishFrame();
      last_publish = std::chrono::steady_clock::now();
    }
    if (running_ && !AllActed() && std::chrono::steady_clock::now() - last_progress > 5s) {
      std::string missing;
      for (std::size_t i = 0; i < acted_.size(); ++i) {
        if (!acted_[i]) missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
      }
      ctx_.log().warn("episode {} frame {}: still waiting for agents {}", episode_, frame_,
                      missing);
      last_progress = std::chrono::steady_clock::now();
    }
  }
  return 0;
}

}  // namespace brids::sim
