#include "perception/tracker/pose_score.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <utility>

namespace brids::perception {

PoseScore ScorePoses(const std::vector<PoseRow>& truth, const std::vector<PoseRow>& tracked,
                     EntityKind kind, std::int64_t heading_from_frame) {
  std::map<std::pair<std::int64_t, std::uint32_t>, const TrackedPose*> truth_at;
  for (const auto& r : truth) {
    if (r.pose.kind == kind) truth_at[{r.frame, r.pose.entity_id}] = &r.pose;
  }
  PoseScore s;
  s.truth_rows = static_cast<std::int64_t>(truth_at.size());
  double se = 0.0;
  double sh = 0.0;
  std::int64_t nh = 0;
  for (const auto& r : tracked) {
    if (r.pose.kind != kind || r.pose.state != TrackState::kMeasured) continue;
    const auto it = truth_at.find({r.frame, r.pose.entity_id});
    if (it == truth_at.end()) {
      ++s.wrong_id;
      continue;
    }
    ++s.detected;
    const double e = (r.pose.pose.position - it->second->pose.position).norm();
    se += e * e;
    s.centre_max_mm = std::max(s.centre_max_mm, e);
    if (r.frame >= heading_from_frame) {
      const double d = WrapPi(r.pose.pose.theta - it->second->pose.theta);
      sh += d * d;
      ++nh;
    }
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.detected_fraction =
      s.truth_rows > 0 ? static_cast<double>(s.detected) / static_cast<double>(s.truth_rows) : 0.0;
  s.centre_rms_mm = s.detected > 0 ? std::sqrt(se / static_cast<double>(s.detected)) : kInf;
  s.heading_rms_deg =
      nh > 0 ? std::sqrt(sh / static_cast<double>(nh)) * 180.0 / std::numbers::pi : kInf;
  return s;
}

std::string MissedTargets(const PoseScore& robots, const PoseScore& beetle) {
  std::string out;
  auto check = [&](bool ok, const char* what, double value, const char* unit, double target) {
    if (ok) return;
    char buf[128];
    std::snprintf(buf, sizeof buf, "%s%s %.3g%s vs target %.3g%s", out.empty() ? "" : "; ", what,
                  value, unit, target, unit);
    out += buf;
  };
  check(robots.detected_fraction >= 0.995, "robots detected", 100 * robots.detected_fraction, " %",
        99.5);
  check(robots.centre_rms_mm <= 1.0, "robot centre rms", robots.centre_rms_mm, " mm", 1.0);
  check(robots.heading_rms_deg <= 1.0, "robot heading rms", robots.heading_rms_deg, " deg", 1.0);
  check(beetle.detected_fraction >= 0.99, "beetle detected", 100 * beetle.detected_fraction, " %",
        99.0);
  check(beetle.centre_rms_mm <= 2.0, "beetle centre rms", beetle.centre_rms_mm, " mm", 2.0);
  check(beetle.heading_rms_deg <= 10.0, "beetle heading rms", beetle.heading_rms_deg, " deg", 10.0);
  check(robots.wrong_id + beetle.wrong_id == 0, "poses for unknown ids",
        static_cast<double>(robots.wrong_id + beetle.wrong_id), "", 0);
  return out;
}

std::string Describe(const PoseScore& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "detected %.2f %% (%lld/%lld), centre %.2f mm rms (max %.2f), heading %.2f deg "
                "rms, %lld wrong ids",
                100.0 * s.detected_fraction, static_cast<long long>(s.detected),
                static_cast<long long>(s.truth_rows), s.centre_rms_mm, s.centre_max_mm,
                s.heading_rms_deg, static_cast<long long>(s.wrong_id));
  return buf;
}

}  // namespace brids::perception
