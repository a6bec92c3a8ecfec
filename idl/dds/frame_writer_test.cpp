// FrameSampling (which frames go on brids/frame_sampled) and FrameWriter on a real participant:
// every frame on brids/frame, the sampled ones on brids/frame_sampled. Domain id 221,
// loopback-only.
#include "idl/dds/frame_writer.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include "idl/dds/topics.hpp"

namespace brids::dds {
namespace {

using namespace std::chrono_literals;
const auto t0 = std::chrono::steady_clock::time_point{} + 1h;

TEST(FrameSampling, KeepsFinalAndFirstFramesAndOneAPeriodOfTheRest) {
  FrameSampling t(10ms);
  EXPECT_TRUE(t.Keep(1, false, t0));                 // the first frame seen of episode 1
  EXPECT_FALSE(t.Keep(1, false, t0 + 1ms));          // within the period
  EXPECT_FALSE(t.Keep(1, false, t0 + 9999us));
  EXPECT_TRUE(t.Keep(1, false, t0 + 10ms));          // a period after the last kept one
  EXPECT_FALSE(t.Keep(1, false, t0 + 15ms));         // the period runs from the kept frame
  EXPECT_TRUE(t.Keep(1, true, t0 + 16ms));           // a final frame, always
  EXPECT_TRUE(t.Keep(1, true, t0 + 16ms));           // written again: still final
  EXPECT_TRUE(t.Keep(2, false, t0 + 17ms));          // a new episode's first frame
  EXPECT_FALSE(t.Keep(2, false, t0 + 18ms));
  EXPECT_TRUE(t.Keep(1, false, t0 + 19ms));          // an older episode's frame again: kept
  int kept = 0;                                      // a 5 kHz run for 1 s: ~100 kept
  for (int i = 0; i < 5000; ++i) kept += t.Keep(3, false, t0 + 1s + i * 200us);
  EXPECT_EQ(kept, 100);
}

TEST(FrameSampling, ThePeriodIsATenthOfTheSmallestStallTimeout) {
  // runtime.frame_stall_timeout_s may be as small as 0.1 s: the coordinator's stall clock then
  // lags the newest frame by less than a tenth of it.
  EXPECT_THROW(config::ParseConfig("", "<defaults>", {"runtime.frame_stall_timeout_s=0.099"}),
               config::ConfigError);
  EXPECT_NO_THROW(config::ParseConfig("", "<defaults>", {"runtime.frame_stall_timeout_s=0.1"}));
  EXPECT_LE(std::chrono::duration<double>(kFrameSamplePeriod).count(), 0.1 / 10);
}

TEST(FrameWriter, EveryFrameOnTheFrameTopicTheSampledOnesOnTheOther) {
  auto log = std::make_shared<spdlog::logger>("frame-writer-test",
                                              std::make_shared<spdlog::sinks::null_sink_mt>());
  NodeContext ctx(config::ParseConfig("", "<defaults>", {"runtime.domain_id=221"}), 221,
                  "frame-writer-test", log);
  NodeContext observer(ctx, "frame-writer-test-observer", log);  // its own participant
  QosOptions deep = observer.qos_options();
  deep.history_depth = 1000;
  Reader<wire::Frame> every(observer.participant(), kFrameTopic, deep);
  Reader<wire::Frame> sampled(observer.participant(), kFrameSampledTopic, deep);
  // A period of 1 h: of a burst of frames only each episode's first and final ones are sampled.
  FrameWriter writer(ctx, 1h);
  ASSERT_TRUE(writer.AwaitReaders(1, 1));
  for (std::uint32_t episode = 1; episode <= 2; ++episode) {
    for (std::uint32_t n = 0; n <= 200; ++n) {
      writer.Write({.episode = episode, .number = n, .truncated = n == 200});
    }
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> all, kept;  // episode, number
  const auto deadline = In(10s);
  while ((all.size() < 402 || kept.size() < 4) && Clock::now() < deadline) {
    for (const auto& s : every.Take()) all.emplace_back(s.data.episode, s.data.number);
    for (const auto& s : sampled.Take()) kept.emplace_back(s.data.episode, s.data.number);
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(all.size(), 402u);
  EXPECT_EQ(all.front(), std::make_pair(1u, 0u));
  EXPECT_EQ(all.back(), std::make_pair(2u, 200u));
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> want{
      {1, 0}, {1, 200}, {2, 0}, {2, 200}};
  EXPECT_EQ(kept, want);
}

}  // namespace
}  // namespace brids::dds
