// Every BRIDS topic as a compile-time list, for the code that handles all of them (recorder,
// replay, the recording's decoders).
#pragma once

#include <string>
#include <tuple>
#include <vector>

#include "idl/dds/topics.hpp"

namespace brids::record {

inline constexpr auto kAllTopics = std::make_tuple(
    dds::kPoseTopic, dds::kFrameTopic, dds::kTruthTopic, dds::kActionTopic, dds::kEStopTopic,
    dds::kEpisodeTopic, dds::kOperatorTopic, dds::kEpisodeStatsTopic, dds::kQTableTopic,
    dds::kMergedQTableTopic, dds::kEpisodeRecordTopic, dds::kTelemetryTopic, dds::kRobotTruthTopic,
    dds::kPartialQTableTopic, dds::kFrameSampledTopic);
static_assert(std::tuple_size_v<decltype(kAllTopics)> == dds::kAllTopicNames.size(),
              "a topic was added to idl/dds/topics.hpp: add it to kAllTopics");

// Calls f(topic_def) for every topic, in the order of dds::kAllTopicNames.
template <typename F>
void ForEachTopic(F&& f) {
  std::apply([&](const auto&... topic) { (f(topic), ...); }, kAllTopics);
}

inline std::vector<std::string> AllTopicNames() {
  return {dds::kAllTopicNames.begin(), dds::kAllTopicNames.end()};
}

}  // namespace brids::record
