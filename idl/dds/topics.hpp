// The topic table of BRIDS: every topic name, its message type and its QoS profile, once.
// Topic<T> / Reader<T> / Writer<T> take a TopicDef<T>, so a topic cannot be created with
// the wrong type or profile.
#pragma once

#include <array>
#include <string_view>

#include "idl/dds/messages.hpp"
#include "idl/dds/qos_profiles.hpp"

namespace brids::dds {

template <typename T>
struct TopicDef {
  using Type = T;
  std::string_view name;
  QosProfile profile;
};

inline constexpr TopicDef<wire::Pose> kPoseTopic{"brids/pose", QosProfile::kPose};
inline constexpr TopicDef<wire::Frame> kFrameTopic{"brids/frame", QosProfile::kFrame};
// The frames the nodes off the frame's path read (the coordinator): each episode's first and
// final frames and about one a sampling period between them (idl/dds/frame_writer.hpp).
inline constexpr TopicDef<wire::Frame> kFrameSampledTopic{"brids/frame_sampled",
                                                          QosProfile::kFrame};
inline constexpr TopicDef<wire::Pose> kTruthTopic{"brids/truth", QosProfile::kTruth};
// The true pose of each emulated e-puck (brids_epuck_emulator), for the world-only simulator of
// the "emulated real" deployment; not frame-ordered (episode and frame 0).
inline constexpr TopicDef<wire::Pose> kRobotTruthTopic{"brids/robot_truth", QosProfile::kTruth};
inline constexpr TopicDef<wire::Action> kActionTopic{"brids/action", QosProfile::kAction};
inline constexpr TopicDef<wire::EStop> kEStopTopic{"brids/estop", QosProfile::kControl};
inline constexpr TopicDef<wire::EpisodeControl> kEpisodeTopic{"brids/episode",
                                                              QosProfile::kControl};
inline constexpr TopicDef<wire::OperatorCommand> kOperatorTopic{"brids/operator",
                                                                QosProfile::kCommand};
inline constexpr TopicDef<wire::EpisodeStats> kEpisodeStatsTopic{"brids/episode_stats",
                                                                 QosProfile::kLatched};
inline constexpr TopicDef<wire::QTable> kQTableTopic{"brids/qtable", QosProfile::kLatched};
inline constexpr TopicDef<wire::MergedQTable> kMergedQTableTopic{"brids/qtable_merged",
                                                                 QosProfile::kLatched};
// sharing.partial_sums: a process hosting several learners sends their tables' sums here
// instead of each table on brids/qtable (wire::PartialQTable).
inline constexpr TopicDef<wire::PartialQTable> kPartialQTableTopic{"brids/qtable_partial",
                                                                   QosProfile::kLatched};
inline constexpr TopicDef<wire::EpisodeRecord> kEpisodeRecordTopic{"brids/episode_record",
                                                                   QosProfile::kLatched};
inline constexpr TopicDef<wire::Telemetry> kTelemetryTopic{"brids/telemetry",
                                                           QosProfile::kTelemetry};

// Every topic name, for tools (recorder, independent readers, tests).
inline constexpr std::array<std::string_view, 15> kAllTopicNames{
    kPoseTopic.name,         kFrameTopic.name,         kTruthTopic.name,
    kActionTopic.name,       kEStopTopic.name,         kEpisodeTopic.name,
    kOperatorTopic.name,     kEpisodeStatsTopic.name,  kQTableTopic.name,
    kMergedQTableTopic.name, kEpisodeRecordTopic.name, kTelemetryTopic.name,
    kRobotTruthTopic.name,   kPartialQTableTopic.name, kFrameSampledTopic.name};

}  // namespace brids::dds
