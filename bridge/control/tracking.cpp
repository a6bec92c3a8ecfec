#include "bridge/control/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace brids::bridge {

namespace {
// 'raw' (any branch) as the angle nearest 'previous' (continuous heading across samples that
// turn less than pi apart).
double Unwrap(double raw, double previous) { return previous + WrapPi(raw - previous); }
}  // namespace

AgreementParams AgreementParams::FromConfig(const config::BridgeTracking& t) {
  return {static_cast<std::int64_t>(std::llround(t.agreement_timeout_s() * 1e9)),
          t.max_disagreement_mm()};
}

MotionAgreement::MotionAgreement(const sim::DiffDriveParams& drive, AgreementParams params)
    : params_(params), half_axle_mm_(0.5 * drive.axle_mm), odometry_(drive, Pose2{}) {}

void MotionAgreement::Steps(std::uint16_t left, std::uint16_t right, std::int64_t sampled_ns) {
  Pose2 p = odometry_.Update(left, right);
  if (!odometry_samples_.empty()) {
    if (sampled_ns < odometry_samples_.back().ns) return;
    p.theta = Unwrap(p.theta, odometry_samples_.back().pose.theta);
  }
  odometry_samples_.push_back({sampled_ns, p});
  Prune();
}

void MotionAgreement::Tracked(const Pose2& p, std::int64_t captured_ns) {
  Pose2 q = p;
  if (!tracked_.empty()) {
    if (captured_ns < tracked_.back().ns) return;
    q.theta = Unwrap(p.theta, tracked_.back().pose.theta);
  }
  tracked_.push_back({captured_ns, q});
  Prune();
}

void MotionAgreement::Prune() {
  if (!tracked_.empty()) {
    const std::int64_t keep_from = tracked_.back().ns - params_.window_ns;
    while (tracked_.size() > 1 && tracked_[1].ns <= keep_from) tracked_.pop_front();
  }
  if (!odometry_samples_.empty()) {
    std::int64_t keep_from = odometry_samples_.back().ns - params_.window_ns;
    if (!tracked_.empty()) keep_from = std::min(keep_from, tracked_.front().ns);
    while (odometry_samples_.size() > 1 && odometry_samples_[1].ns <= keep_from) {
      odometry_samples_.pop_front();
    }
  }
}

Pose2 MotionAgreement::OdometryAt(std::int64_t ns) const {
  const auto after = std::upper_bound(odometry_samples_.begin(), odometry_samples_.end(), ns,
                                      [](std::int64_t t, const Sample& s) { return t < s.ns; });
  if (after == odometry_samples_.begin()) return after->pose;
  const Sample& before = *std::prev(after);
  if (after == odometry_samples_.end()) return before.pose;
  const double f = static_cast<double>(ns - before.ns) / static_cast<double>(after->ns - before.ns);
  return {before.pose.position + f * (after->pose.position - before.pose.position),
          before.pose.theta + f * (after->pose.theta - before.pose.theta)};
}

AgreementCheck MotionAgreement::Compare(const Mark& from, const Mark& to) const {
  const Vec2 tracked = to.tracked.pose.position - from.tracked.pose.position;
  // Odometry's frame is its own: its displacement is turned so that its heading at 'from'
  // is the tracked one.
  const double a = from.tracked.pose.theta - from.odometry.theta;
  const Vec2 d = to.odometry.position - from.odometry.position;
  const Vec2 odometry(std::cos(a) * d.x() - std::sin(a) * d.y(),
                      std::sin(a) * d.x() + std::cos(a) * d.y());
  const double turn_error = std::abs((to.tracked.pose.theta - from.tracked.pose.theta) -
                                     (to.odometry.theta - from.odometry.theta));
  AgreementCheck c;
  c.from_ns = from.tracked.ns;
  c.to_ns = to.tracked.ns;
  c.tracked_mm = tracked.norm();
  c.odometry_mm = odometry.norm();
  c.error_mm = std::max((tracked - odometry).norm(), turn_error * half_axle_mm_);
  return c;
}

void MotionAgreement::Restart() {
  while (tracked_.size() > 1) tracked_.pop_front();
  last_ = AgreementCheck{};
  Prune();
}

void MotionAgreement::Clear() {
  anchor_.reset();
  driven_ = false;
  Restart();
}

MotionAgreement::Change MotionAgreement::Update(bool driven) {
  if (!anchor_ && !driven) {
    driven_ = false;
    Restart();
    return Change::kNone;
  }
  if (!anchor_ && !driven_) {  // starts being driven: judged from the latest pose on
    driven_ = true;
    Restart();
    return Change::kNone;
  }
  if (odometry_samples_.empty() || tracked_.empty()) return Change::kNone;
  // The latest pose odometry covers (step samples come every link cycle).
  auto to = std::upper_bound(tracked_.begin(), tracked_.end(), odometry_samples_.back().ns,
                             [](std::int64_t t, const Sample& s) { return t < s.ns; });
  if (to == tracked_.begin()) return Change::kNone;
  --to;
  const Mark end{*to, OdometryAt(to->ns)};
  if (anchor_) {
    const AgreementCheck c = Compare(*anchor_, end);
    if (c.error_mm > 0.5 * params_.max_disagreement_mm) {
      last_ = c;
      return Change::kNone;
    }
    anchor_.reset();
    driven_ = false;
    Restart();
    last_ = c;
    return Change::kAgreesAgain;
  }
  // The window's start: the latest pose captured a window or more before the end, else the
  // oldest since the restart.
  if (to == tracked_.begin()) return Change::kNone;
  auto from = tracked_.begin();
  while (std::next(from) != to && std::next(from)->ns <= to->ns - params_.window_ns) ++from;
  const Mark start{*from, OdometryAt(from->ns)};
  last_ = Compare(start, end);
  if (last_.error_mm <= params_.max_disagreement_mm) return Change::kNone;
  anchor_ = start;
  return Change::kDisagrees;
}

}  // namespace brids::bridge
