#include "bridge/node/bridge_node.hpp"

#include <algorithm>
#include <cmath>

namespace brids::bridge {

using Clock = std::chrono::steady_clock;

namespace {
std::int64_t SecondsToNs(double s) { return static_cast<std::int64_t>(s * 1e9); }
}  // namespace

BridgeNode::BridgeNode(dds::NodeContext& ctx)
    : ctx_(ctx),
      motion_(
          MotionParams::FromConfig(ctx.config().world().robot(), ctx.config().bridge().control())),
      odometry_gap_ns_(SecondsToNs(ctx.config().bridge().timeouts().odometry_gap_s())),
      start_(Clock::now()),
      actions_(ctx.MakeReader(dds::kActionTopic)),
      poses_(ctx.MakeReader(dds::kPoseTopic)),
      estop_(ctx, "all motors"),
      telemetry_(ctx.MakeWriter(dds::kTelemetryTopic)),
      waitset_(ctx.MakeWaitSet()) {
  const config::Bridge& b = ctx.config().bridge();
  for (const config::RobotLink& link : b.robot()) {
    config::RobotLink resolved = link;
    if (link.kind() == config::RobotLink::SERIAL) {
      if (link.device().empty()) {
        throw std::invalid_argument("bridge.robot[" + std::to_string(link.robot_id()) +
                                    "]: SERIAL link without a device");
      }
      resolved.set_device(ctx.loaded_config().Resolve(link.device()).string());
    }
    if (!link.actuator_device().empty()) {
      resolved.set_actuator_device(ctx.loaded_config().Resolve(link.actuator_device()).string());
    }
    const auto id = static_cast<std::int32_t>(link.robot_id());
    if (robots_.count(id) != 0) {
      throw std::invalid_argument("bridge.robot: robot id " + std::to_string(id) + " listed twice");
    }
    robots_.emplace(id, Robot{std::make_unique<RobotWorker>(resolved, b),
                              Watchdog(SecondsToNs(b.timeouts().watchdog_s())),
                              PoseTracker(motion_.drive, odometry_gap_ns_), std::nullopt,
                              board::State{}, StopReason::kNoCommand, 0});
  }
  // Poses of the deployment's robots (episode.agents) and of any robot listed here.
  pose_ids_ = ctx.config().episode().agents();
  for (const auto& [id, robot] : robots_)
    pose_ids_ = std::max(pose_ids_, static_cast<std::uint32_t>(id));
  waitset_.AttachData(actions_);
  waitset_.AttachData(poses_);
  estop_.AttachTo(waitset_);
}

std::int64_t BridgeNode::NowNs() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start_).count();
}

std::int64_t BridgeNode::CaptureNs(const wire::Pose& p, std::int64_t now) {
  if (odometry_gap_ns_ == 0) return now;  // no odometry: nothing to carry a pose forward with
  const std::int64_t age = dds::StampNowNs() - p.stamp_ns;
  if (p.stamp_ns > 0 && std::abs(age) <= odometry_gap_ns_) {
    return now - std::max<std::int64_t>(age, 0);  // a little ahead: clocks a little apart
  }
  if (unaged_poses_++ % 1000 != 0) return now;
  if (p.stamp_ns <= 0) {
    ctx_.log().warn(
        "pose of robot {} carries no stamp_ns: taken as captured when it arrived [{} such poses]",
        p.entity_id, unaged_poses_);
  } else {
    ctx_.log().warn(
        "pose of robot {} is stamped {:.0f} ms {} this host's clock, beyond the odometry gap (are "
        "the hosts' clocks synchronised?): taken as captured when it arrived [{} such poses]",
        p.entity_id, static_cast<double>(std::abs(age)) / 1e6, age > 0 ? "behind" : "ahead of",
        unaged_poses_);
  }
  return now;
}

void BridgeNode::TakeInputs(std::int64_t now) {
  estop_.Update();
  for (auto& s : poses_.Take()) {
    if (!s.info.valid) continue;
    const wire::Pose& p = s.data;
    if (const std::string why = dds::PoseProblem(p, ctx_.config().world(), pose_ids_);
        !why.empty()) {
      ++rejected_;
      ctx_.log().warn("rejected pose of entity {} (publication {:#x}): {} [{} rejected]",
                      p.entity_id, s.info.publication, why, rejected_);
      continue;
    }
    if (p.kind == wire::EntityKind::kInsect) {
      beetle_ = Vec2(p.x_mm, p.y_mm);
      beetle_ns_ = now;
      continue;
    }
    auto it = robots_.find(p.entity_id);
    if (it == robots_.end()) continue;  // a robot another bridge drives
    it->second.tracker.Tracked(Pose2{{p.x_mm, p.y_mm}, p.theta_rad}, CaptureNs(p, now));
    it->second.watchdog.PoseReceived(now);
  }
  for (auto& s : actions_.Take()) {
    if (!s.info.valid) continue;
    const wire::Action& a = s.data;
    auto it = robots_.find(a.agent_id);
    if (it == robots_.end()) continue;
    if (!std::isfinite(a.target_x_mm) || !std::isfinite(a.target_y_mm)) {
      ++rejected_;
      ctx_.log().warn("rejected action for robot {}: non-finite target [{} rejected]", a.agent_id,
                      rejected_);
      continue;
    }
    Robot& r = it->second;
    r.target = Vec2(a.target_x_mm, a.target_y_mm);
    r.actuators = {a.actuators.odor_pump_1, a.actuators.odor_pump_2, a.actuators.fan_1,
                   a.actuators.fan_2, a.actuators.vibration};
    r.watchdog.CommandReceived(now);
  }
}

void BridgeNode::Control(std::int64_t now) {
  const std::int64_t beetle_timeout = SecondsToNs(ctx_.config().bridge().timeouts().watchdog_s());
  const std::optional<Vec2> beetle =
      beetle_ && now - beetle_ns_ <= 4 * beetle_timeout ? beetle_ : std::nullopt;
  for (auto& [id, r] : robots_) {
    const RobotStatus st = r.worker->status();
    if (st.sensors && st.sensors->steps && st.cycles_ok != r.last_cycles) {
      r.tracker.Steps(
          (*st.sensors->steps)[0], (*st.sensors->steps)[1],
          std::chrono::duration_cast<std::chrono::nanoseconds>(st.sensors_time - start_).count());
      r.last_cycles = st.cycles_ok;
    }
    StopReason why = estop_.engaged() ? StopReason::kEStop : r.watchdog.Check(now);
    const std::optional<Pose2> pose = r.tracker.Estimate(now);
    if (why == StopReason::kNone && !pose) why = StopReason::kNoPose;
    if (why == StopReason::kNone && st.state == LinkState::kDown) why = StopReason::kLinkDown;
    if (why != r.stopped) {
      if (why != StopReason::kNone) {
        ctx_.log().info("robot {}: motors stopped ({})", id, ToString(why));
      } else {
        ctx_.log().info("robot {}: driving", id);
      }
      r.stopped = why;
    }
    if (why != StopReason::kNone || !r.target) {
      r.worker->Command({});
      r.worker->SetActuators(board::State{});
      continue;
    }
    r.worker->Command(ComputeWheels(*pose, *r.target, beetle, motion_));
    r.worker->SetActuators(r.actuators);
  }
}

// The bridge's stop reasons are numbered as the wire's RobotStopReason.
static_assert(static_cast<int>(StopReason::kLinkDown) ==
              static_cast<int>(wire::RobotStopReason::kLinkDown));

void BridgeNode::PublishTelemetry() {
  for (auto& [id, r] : robots_) {
    // The link's first problem of each cause, then its periodic summaries.
    for (const std::string& line : r.worker->TakeLog()) ctx_.log().warn("{}", line);
    const RobotStatus st = r.worker->status();
    wire::Telemetry t;
    t.robot_id = id;
    t.link_state = static_cast<wire::LinkState>(st.state);
    t.reply_latency_ms = st.reply_latency_ms;
    if (st.sensors) {
      if (st.sensors->battery_raw) t.battery_v = *st.sensors->battery_raw;  // raw ADC (e-puck2)
      if (st.sensors->proximity) t.proximity = *st.sensors->proximity;
      if (st.sensors->steps) {
        t.left_steps = static_cast<std::int16_t>((*st.sensors->steps)[0]);
        t.right_steps = static_cast<std::int16_t>((*st.sensors->steps)[1]);
      }
    }
    t.stamp_ns = dds::StampNowNs();
    t.stop_reason = static_cast<wire::RobotStopReason>(r.stopped);
    t.cycles_ok = st.cycles_ok;
    t.reply_timeouts = st.timeouts;
    t.rejected_replies = st.rejections + st.failed_replies + st.late_replies;
    t.reconnects = st.connects > 0 ? st.connects - 1 : 0;
    telemetry_.Write(t);
  }
}

int BridgeNode::Run() {
  if (robots_.empty()) {
    ctx_.log().error("bridge: no robots configured (bridge.robot)");
    return 2;
  }
  for (auto& [id, r] : robots_) {
    ctx_.log().info("{}: {}", r.worker->where(), r.worker->protocol_name());
    r.worker->Start();
  }
  const auto& t = ctx_.config().bridge().timeouts();
  const auto control_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(t.control_period_s()));
  const auto telemetry_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(t.telemetry_period_s()));
  auto next_control = Clock::now();
  auto next_telemetry = Clock::now();
  while (!ctx_.StopRequested()) {
    waitset_.Wait(std::min(next_control, next_telemetry));
    const std::int64_t now = NowNs();
    TakeInputs(now);
    if (Clock::now() >= next_control) {
      Control(now);
      next_control += control_period;
      if (next_control < Clock::now()) next_control = Clock::now() + control_period;
    }
    if (Clock::now() >= next_telemetry) {
      PublishTelemetry();
      next_telemetry += telemetry_period;
      if (next_telemetry < Clock::now()) next_telemetry = Clock::now() + telemetry_period;
    }
  }
  ctx_.log().info("bridge stopping: motors of every robot stopped");
  for (auto& [id, r] : robots_) r.worker->Command({});
  for (auto& [id, r] : robots_) r.worker->Stop();
  return 0;
}

}  // namespace brids::bridge
