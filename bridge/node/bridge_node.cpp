#include "bridge/node/bridge_node.hpp"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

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
      fence_(
          Geofence::FromConfig(ctx.config().world(), ctx.config().bridge().geofence_margin_mm())),
      target_fence_(fence_.Inset(motion_.tolerance_mm)),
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
    robots_.emplace(
        id, Robot{.worker = std::make_unique<RobotWorker>(resolved, b, motion_.drive.mm_per_step()),
                  .watchdog = Watchdog(SecondsToNs(b.timeouts().watchdog_s())),
                  .tracker = PoseTracker(motion_.drive, odometry_gap_ns_),
                  .target = std::nullopt,
                  .actuators = board::State{},
                  .agreement =
                      MotionAgreement(motion_.drive, AgreementParams::FromConfig(b.tracking()))});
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
  // Stale or ahead? One late pose says nothing about clocks; a stamp in the future does, and
  // so do stamps that are all late by about the same (the median of the last kRecent).
  constexpr std::size_t kRecent = 25;
  const std::int64_t age = dds::StampNowNs() - p.stamp_ns;
  StampTrust trust = StampTrust::kUnstamped;
  if (p.stamp_ns > 0) {
    recent_ages_.push_back(age);
    if (recent_ages_.size() > kRecent) recent_ages_.pop_front();
    std::vector<std::int64_t> ages(recent_ages_.begin(), recent_ages_.end());
    std::nth_element(ages.begin(), ages.begin() + static_cast<std::ptrdiff_t>(ages.size() / 2),
                     ages.end());
    const std::int64_t median = ages[ages.size() / 2];
    if (std::abs(age) <= odometry_gap_ns_) {
      return now - std::max<std::int64_t>(age, 0);  // a little ahead: clocks a little apart
    }
    trust = age < 0                                                       ? StampTrust::kAhead
            : recent_ages_.size() == kRecent && median > odometry_gap_ns_ ? StampTrust::kOffset
                                                                          : StampTrust::kStale;
    if (trust == StampTrust::kOffset) {
      if (untrusted_stamps_[trust]++ % 1000 == 0) {
        ctx_.log().warn(
            "poses are stamped {:.0f} ms behind this host's clock (median of the last {}), "
            "beyond the odometry gap: the writer's clock is behind this host's or every pose is "
            "that late (are the hosts' clocks synchronised?); robot {}'s pose taken as captured "
            "when it arrived [{} such poses]",
            static_cast<double>(median) / 1e6, kRecent, p.entity_id, untrusted_stamps_[trust]);
      }
      return now;
    }
  }
  const std::uint64_t n = untrusted_stamps_[trust]++;
  if (n % 1000 != 0) return now;
  switch (trust) {
    case StampTrust::kUnstamped:
      ctx_.log().warn(
          "pose of robot {} carries no stamp_ns: taken as captured when it arrived [{} such "
          "poses]",
          p.entity_id, n + 1);
      break;
    case StampTrust::kAhead:
      ctx_.log().warn(
          "pose of robot {} is stamped {:.0f} ms ahead of this host's clock, beyond the odometry "
          "gap: the writer's clock is ahead of this host's (are the hosts' clocks "
          "synchronised?); taken as captured when it arrived [{} such poses]",
          p.entity_id, static_cast<double>(-age) / 1e6, n + 1);
      break;
    default:
      ctx_.log().warn(
          "pose of robot {} is stale by {:.0f} ms (its stamp), beyond the odometry gap: taken "
          "as captured when it arrived [{} such poses]",
          p.entity_id, static_cast<double>(age) / 1e6, n + 1);
  }
  return now;
}

void BridgeNode::TakeInputs(std::int64_t now) {
  for (const wire::OperatorCommand& c : estop_.Update()) {
    if (c.command != wire::OperatorCommandKind::kClearEstop) continue;
    for (auto& [id, r] : robots_) {
      if (!r.agreement.disagrees()) continue;
      r.agreement.Clear();
      ctx_.log().info("robot {}: the tracking stop is cleared by the operator (CLEAR_ESTOP)", id);
    }
  }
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
    const Pose2 pose{{p.x_mm, p.y_mm}, p.theta_rad};
    const std::int64_t captured = CaptureNs(p, now);
    it->second.tracker.Tracked(pose, captured);
    it->second.agreement.Tracked(pose, captured);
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
    ClampTarget(a.agent_id, r, Vec2(a.target_x_mm, a.target_y_mm));
    r.actuators = {a.actuators.odor_pump_1, a.actuators.odor_pump_2, a.actuators.fan_1,
                   a.actuators.fan_2, a.actuators.vibration};
    r.watchdog.CommandReceived(now);
  }
}

void BridgeNode::ClampTarget(std::int32_t id, Robot& r, const Vec2& asked) {
  r.target = target_fence_.Clamp(asked);
  if (*r.target == asked) return;
  ++r.targets_clamped;
  const auto t = Clock::now();
  if (r.clamps_logged != 0 && t - r.clamp_logged < std::chrono::seconds(10)) return;
  ctx_.log().warn(
      "robot {}: target ({:.0f}, {:.0f}) mm is outside the geofence ({}), clamped to ({:.0f}, "
      "{:.0f}) mm [{} targets clamped, {} since the last such line]",
      id, asked.x(), asked.y(), fence_.Describe(), r.target->x(), r.target->y(), r.targets_clamped,
      r.targets_clamped - r.clamps_logged);
  r.clamp_logged = t;
  r.clamps_logged = r.targets_clamped;
}

StopReason BridgeNode::StopCheck(std::int32_t id, Robot& r, const RobotStatus& st,
                                 const std::optional<Pose2>& pose, const WheelCommand& wanted,
                                 std::int64_t now) {
  StopReason why = estop_.engaged() ? StopReason::kEStop : r.watchdog.Check(now);
  if (why == StopReason::kNone && !pose) why = StopReason::kNoPose;
  if (why == StopReason::kNone && st.state == LinkState::kDown) why = StopReason::kLinkDown;
  // The tracked motion is judged while the wheels are to turn; a disagreement stays latched
  // whatever else stops the robot meanwhile.
  const MotionAgreement::Change change =
      r.agreement.Update(why == StopReason::kNone && wanted != WheelCommand{});
  const AgreementCheck& c = r.agreement.last();
  if (change == MotionAgreement::Change::kDisagrees) {
    r.stop_detail = fmt::format(
        "robot {} stopped: over {:.2f} s of driving its tracked pose moved {:.0f} mm while its "
        "wheel odometry moved {:.0f} mm ({:.0f} mm apart, limit {:.0f} mm), so the poses do not "
        "follow the robot (a frozen image, a wrong marker or a stuck robot), and it is driven "
        "again when they agree again or on an operator CLEAR_ESTOP",
        id, c.seconds(), c.tracked_mm, c.odometry_mm, c.error_mm,
        r.agreement.params().max_disagreement_mm);
    ctx_.log().warn("{}", r.stop_detail);
  } else if (change == MotionAgreement::Change::kAgreesAgain) {
    ctx_.log().info(
        "robot {}: its tracked pose agrees with its wheel odometry again ({:.0f} mm apart over "
        "{:.2f} s since the stop's window began)",
        id, c.error_mm, c.seconds());
  }
  if (why == StopReason::kNone && r.agreement.disagrees()) why = StopReason::kTrackingDisagrees;
  if (why == StopReason::kNone && !fence_.Contains(pose->position)) {
    why = StopReason::kOutsideFence;
    if (r.stopped != why) {
      r.stop_detail = fmt::format(
          "robot {} is at ({:.0f}, {:.0f}) mm, outside the geofence ({}): it only turns or "
          "moves back in",
          id, pose->position.x(), pose->position.y(), fence_.Describe());
      ctx_.log().warn("{}", r.stop_detail);
    }
  }
  if (why != r.stopped) {
    if (why == StopReason::kNone) {
      ctx_.log().info("robot {}: driving", id);
      r.stop_detail.clear();
    } else if (why != StopReason::kTrackingDisagrees && why != StopReason::kOutsideFence) {
      ctx_.log().info("robot {}: motors stopped ({})", id, ToString(why));
      r.stop_detail = ToString(why);
    }
    r.stopped = why;
  }
  return why;
}

void BridgeNode::Control(std::int64_t now) {
  const std::int64_t beetle_timeout = SecondsToNs(ctx_.config().bridge().timeouts().watchdog_s());
  const std::optional<Vec2> beetle =
      beetle_ && now - beetle_ns_ <= 4 * beetle_timeout ? beetle_ : std::nullopt;
  for (auto& [id, r] : robots_) {
    const RobotStatus st = r.worker->status();
    if (st.sensors && st.sensors->steps && st.cycles_ok != r.last_cycles) {
      const std::int64_t sampled =
          std::chrono::duration_cast<std::chrono::nanoseconds>(st.sensors_time - start_).count();
      r.tracker.Steps((*st.sensors->steps)[0], (*st.sensors->steps)[1], sampled);
      r.agreement.Steps((*st.sensors->steps)[0], (*st.sensors->steps)[1], sampled);
      r.last_cycles = st.cycles_ok;
    }
    const std::optional<Pose2> pose = r.tracker.Estimate(now);
    const WheelCommand wanted = pose && r.target
                                    ? ComputeWheels(*pose, *r.target, beetle, motion_, &fence_)
                                    : WheelCommand{};
    const StopReason why = StopCheck(id, r, st, pose, wanted, now);
    if ((why != StopReason::kNone && why != StopReason::kOutsideFence) || !r.target) {
      r.worker->Command({});
      r.worker->SetActuators(board::State{});
      continue;
    }
    r.worker->Command(wanted);
    r.worker->SetActuators(r.actuators);
  }
}

// The bridge's stop reasons are numbered as the wire's RobotStopReason.
static_assert(static_cast<int>(StopReason::kLinkDown) ==
              static_cast<int>(wire::RobotStopReason::kLinkDown));
static_assert(static_cast<int>(StopReason::kTrackingDisagrees) ==
              static_cast<int>(wire::RobotStopReason::kTrackingDisagrees));
static_assert(static_cast<int>(StopReason::kOutsideFence) ==
              static_cast<int>(wire::RobotStopReason::kOutsideFence));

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
    t.stop_detail = r.stop_detail;
    t.targets_clamped = r.targets_clamped;
    t.tracking_error_mm = r.agreement.last().error_mm;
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
