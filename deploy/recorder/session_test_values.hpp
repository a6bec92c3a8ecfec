// Test values shared by the recording unit tests: one sample of every wire type with every
// member set to something distinct (seeded), and a fresh scratch directory.
#pragma once

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "deploy/recorder/session.hpp"

namespace brids::record::test {

inline std::filesystem::path TestDir(const std::string& name) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test-out" / "record" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The what() of the E 'f' throws ("" if it throws nothing).
template <typename E, typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

inline std::vector<WireValue> EveryType(std::uint32_t k) {
  std::mt19937 rng(k);
  std::uniform_real_distribution<double> u(-1000, 1000);
  wire::Telemetry t{7, wire::LinkState::kDegraded, u(rng), u(rng), {}, -5, 6, 77};
  t.stop_reason = wire::RobotStopReason::kTrackingDisagrees;
  t.stop_detail = "tracked pose did not follow odometry for 2.0 s";
  t.cycles_ok = 1000 + k;
  t.reply_timeouts = 3;
  t.rejected_replies = 4;
  t.reconnects = 5;
  t.targets_clamped = 6;
  t.tracking_error_mm = u(rng);
  wire::EpisodeStats stats{2, 3, 500, u(rng), 0.5, u(rng), u(rng), u(rng), u(rng), u(rng)};
  stats.unobserved_frames = 40 + k;
  stats.remark = "no fresh pose of robot 2 for 40 frames";
  for (std::size_t i = 0; i < t.proximity.size(); ++i)
    t.proximity[i] = static_cast<std::uint16_t>(i * 11 + k);
  return {wire::Pose{static_cast<std::int32_t>(k % 4 + 1), wire::EntityKind::kInsect, u(rng),
                     u(rng), u(rng), 2, k, 123456789, wire::PoseSource::kTracker, 0.75},
          wire::Frame{2, k, 99, 4, true, false, 17, u(rng)},
          wire::Action{3, 2, k, 5, u(rng), u(rng), {true, false, true, false, true}, 42},
          wire::EStop{9, true, "operator, key 'e'", 5},
          wire::EpisodeControl{4, wire::EpisodePhase::kAbort, 0xffffffffffffull, "wss", 6, {1, 3}},
          wire::OperatorCommand{wire::OperatorCommandKind::kClearEstop, 8, 7},
          stats,
          wire::QTable{
              1, 3, 2, 3, {u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)}, {1, 2, 3, 4, 5, 6}},
          wire::MergedQTable{
              2, 3, "score_weighted", {1, 2, 3}, {0.2, 0.3, 0.5}, 1, 2, {u(rng), u(rng)}},
          wire::EpisodeRecord{3,
                              true,
                              255,
                              500,
                              u(rng),
                              {1, 2, 3},
                              {{1, 0.9, 0.4}, {2, 0.5, 0.6}},
                              "score_weighted",
                              1234,
                              {3},
                              2,
                              {"agent 3: no statistics within the collection deadline"}},
          t,
          wire::PartialQTable{4,
                              3,
                              "visit_weighted",
                              {4, 5},
                              {12, 30},
                              1,
                              2,
                              {u(rng), u(rng)},
                              {u(rng), u(rng)},
                              {7, 35}}};
}

}  // namespace brids::record::test
