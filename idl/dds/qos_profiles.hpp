// The named QoS profiles of BRIDS: the ONLY place where DDS QoS is built. Readers and
// writers of a topic use the same profile (topics.hpp binds each topic to one), so they
// always match. Every profile has automatic liveliness with a lease of
// QosOptions::liveliness_lease (default 1 s): a process killed with -9 is seen as
// not-alive by the readers of its writers within about that lease.
//
//  profile     reliability  history           durability       other
//  kPose       reliable     keep-last 1       volatile         deadline if options.deadline > 0
//  kFrame      reliable     keep-last 1       volatile
//  kTruth      reliable     keep-last 1       volatile         (brids/truth, brids/robot_truth)
//  kAction     reliable     keep-last 1       volatile         EXCLUSIVE ownership, strength
//  kControl    reliable     keep-last 16      transient-local  (estop, episode control)
//  kCommand    reliable     keep-last 16      volatile         (operator commands: events)
//  kLatched    reliable     keep-last 1       transient-local  (stats, q-tables, partial sums,
//                                                               merged tables, episode records:
//                                                               per instance)
//  kTelemetry  best-effort  keep-last 1       volatile
//
// The depths above are the readers'. Writers of every reliable profile but kControl keep the
// last kWriterHistoryDepth samples per instance (WriterOptions), so a reliable reader that
// falls behind for a moment (a recorder, a viewer, an observer on a loaded machine) still
// receives every sample instead of only the newest, and a late joiner with a deep history
// gets an instance's recent history; a depth-1 reader still ends up with the newest. kLatched
// writers keep kLatchedWriterHistoryDepth: one sample an episode per instance, and a Q-table is
// 46 KB, so 64 of them per merged-table instance grew the coordinator by ~90 MiB at 30 agents
// (tests/soak). kControl writers keep 1 (a late joiner is handed the current episode command
// or e-stop only) and wait for acknowledgements instead (Writer::WaitForAcks); kControl readers
// keep kControlReaderDepth, so commands written in quick succession are all taken, in order: an
// ABORT is not replaced by the START after it, nor an engaged e-stop by the same console's
// release, before the node takes them.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

namespace brids::dds {

enum class QosProfile { kPose, kFrame, kTruth, kAction, kControl, kCommand, kLatched, kTelemetry };

std::string_view ProfileName(QosProfile profile);

// Who may command a robot on brids/action (exclusive ownership: the strongest live writer of
// an instance wins). One table, so the order learner < formation < operator holds by
// construction.
inline constexpr std::int32_t kLearnerStrength = 10;
inline constexpr std::int32_t kFormationStrength = 50;
inline constexpr std::int32_t kOperatorStrength = 100;  // teleop: the human overrides all

struct QosOptions {
  std::chrono::nanoseconds liveliness_lease = std::chrono::seconds(1);
  // kPose only: the maximum period between samples of an instance; 0 = no deadline.
  std::chrono::nanoseconds deadline{0};
  // kAction writers only: the writer's ownership strength (teleop > agents).
  std::int32_t ownership_strength = 0;
  // kCommand only (and keep-last depth of a reader wanting more history): keep-last depth.
  std::int32_t history_depth = 0;  // 0 = the profile's default
  // Writers: who writes, as the writer's user data (readers see it: LiveWriters::Labelled), e.g.
  // AgentLabel(id) on every writer of agent id's node (NodeContext::writer_label); "" = none.
  std::string user_data;
  // Readers: best-effort delivery whatever the profile, for an observer that must never hold
  // a reliable writer back (brids_web: it loses samples instead when it falls behind).
  bool best_effort = false;
};

// The label of the writers of agent 'agent_id' (QosOptions::user_data).
inline std::string AgentLabel(std::int32_t agent_id) { return "agent " + std::to_string(agent_id); }

// RAII owner of a dds_qos_t.
class Qos {
 public:
  Qos();
  ~Qos();
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  [[nodiscard]] const dds_qos_t* get() const { return qos_; }
  [[nodiscard]] dds_qos_t* get() { return qos_; }

 private:
  dds_qos_t* qos_;
};

// Builds the QoS of 'profile' (the table above) with 'options'.
Qos MakeQos(QosProfile profile, const QosOptions& options = {});

// 1024 samples an instance: a lockstep frame takes a few ms on an idle machine, so 64 were
// overwritten within a few hundred ms, about as long as a reader's process can go unscheduled
// on a loaded 2-core machine (the CI's recorder test once saw 81 of the 82 frame markers the
// recorder got). 1024 is seconds of lockstep or 20 s at 50 Hz; a writer
// keeps only what a reliable reader has not acknowledged, so it costs memory only while one
// lags (at most 1024 × ~100 B per pose instance).
inline constexpr std::int32_t kWriterHistoryDepth = 1024;
inline constexpr std::int32_t kLatchedWriterHistoryDepth = 8;
inline constexpr std::int32_t kControlReaderDepth = 16;
// 'options' for a writer of 'profile' (see the table above).
QosOptions WriterOptions(QosProfile profile, QosOptions options);

}  // namespace brids::dds
