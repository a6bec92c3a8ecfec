// The e-stop latch, and the latch fed from a real participant on private domains (228, 229).
#include "idl/dds/estop.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <iostream>
#include <sstream>
#include <vector>

namespace brids::dds {
namespace {

TEST(EStopLatch, LatchesUntilClearedByTheOperator) {
  EStopLatch l;
  EXPECT_FALSE(l.engaged());
  l.Engage(7, "teleop key");
  l.Engage(8, "second");
  EXPECT_TRUE(l.engaged());
  EXPECT_NE(l.reason().find("source 7"), std::string::npos);  // first reason kept
  l.IgnoredRelease();
  EXPECT_TRUE(l.engaged());
  EXPECT_EQ(l.ignored_releases(), 1U);
  EXPECT_TRUE(l.Clear());
  EXPECT_FALSE(l.engaged());
  EXPECT_FALSE(l.Clear());
}

// Engaged by one source, not released by an EStop release sample nor by another operator
// command, released by CLEAR_ESTOP; each step logged with its source; every operator command
// taken is handed back to the node (the simulator acts on START and ABORT), CLEAR_ESTOP too.
TEST(EStopWatch, EngagedFromTheBusAndClearedOnlyByTheOperator) {
  std::ostringstream out;
  auto log = std::make_shared<spdlog::logger>(
      "estop-test", std::make_shared<spdlog::sinks::ostream_sink_mt>(out));
  NodeContext ctx(config::LoadedConfig{}, 228, "estop-test", log);
  EStopWatch watch(ctx, "every test robot");
  WaitSet waitset = ctx.MakeWaitSet();
  watch.AttachTo(waitset);
  Writer<wire::EStop> estop = ctx.MakeWriter(kEStopTopic);
  Writer<wire::OperatorCommand> op = ctx.MakeWriter(kOperatorTopic);
  ASSERT_TRUE(estop.WaitForReaders(1, In(std::chrono::seconds(10))));
  ASSERT_TRUE(op.WaitForReaders(1, In(std::chrono::seconds(10))));
  std::vector<wire::OperatorCommandKind> handed;  // what Update returned, in order
  const auto until = [&](const std::function<bool()>& done) {
    const Deadline end = In(std::chrono::seconds(10));
    while (Clock::now() < end) {
      waitset.Wait(In(std::chrono::milliseconds(50)));
      for (const wire::OperatorCommand& c : watch.Update()) handed.push_back(c.command);
      if (done()) return true;
    }
    return false;
  };
  const auto handed_back = [&](wire::OperatorCommandKind k) {
    return std::find(handed.begin(), handed.end(), k) != handed.end();
  };
  const auto logged = [&](const std::string& s) { return out.str().find(s) != std::string::npos; };

  EXPECT_TRUE(watch.Update().empty());
  EXPECT_FALSE(watch.engaged());
  estop.Write({.source_id = 3, .engaged = true, .reason = "key e"});
  ASSERT_TRUE(until([&] { return watch.engaged(); }));
  EXPECT_TRUE(logged("E-STOP from source 3: key e — every test robot stopped until CLEAR_ESTOP"))
      << out.str();
  estop.Write({.source_id = 3, .engaged = false, .reason = "released"});
  op.Write({.command = wire::OperatorCommandKind::kStartEpisode, .source_id = 4});
  ASSERT_TRUE(until([&] {
    return watch.latch().ignored_releases() == 1 &&
           handed_back(wire::OperatorCommandKind::kStartEpisode);
  }));
  EXPECT_TRUE(watch.engaged()) << "neither the release nor START_EPISODE cleared it";
  EXPECT_TRUE(logged("estop release from source 3 ignored")) << out.str();
  op.Write({.command = wire::OperatorCommandKind::kClearEstop, .source_id = 4});
  ASSERT_TRUE(until([&] { return !watch.engaged(); }));
  EXPECT_TRUE(logged("e-stop cleared by operator (source 4)")) << out.str();
  EXPECT_EQ(handed,
            (std::vector<wire::OperatorCommandKind>{wire::OperatorCommandKind::kStartEpisode,
                                                    wire::OperatorCommandKind::kClearEstop}));
}

// An e-stop and, before the node takes it, a release from the same source (one instance):
// the reader keeps both (kControlReaderDepth), so the release cannot replace the e-stop in
// its history. It latches, and the release is counted as ignored.
TEST(EStopWatch, AnEStopReleasedAtOnceStillLatches) {
  auto log = std::make_shared<spdlog::logger>(
      "estop-test", std::make_shared<spdlog::sinks::ostream_sink_mt>(std::cerr));
  NodeContext ctx(config::LoadedConfig{}, 229, "estop-test", log);
  EStopWatch watch(ctx, "every test robot");
  Writer<wire::EStop> estop = ctx.MakeWriter(kEStopTopic);
  ASSERT_TRUE(estop.WaitForReaders(1, In(std::chrono::seconds(10))));
  estop.Write({.source_id = 5, .engaged = true, .reason = "console 5"});
  estop.Write({.source_id = 5, .engaged = false, .reason = "console 5 released"});
  ASSERT_TRUE(estop.WaitForAcks(In(std::chrono::seconds(10))));  // both in the reader's history
  watch.Update();                                                // takes them in order
  EXPECT_TRUE(watch.engaged());
  EXPECT_NE(watch.latch().reason().find("source 5"), std::string::npos) << watch.latch().reason();
  EXPECT_EQ(watch.latch().ignored_releases(), 1U);
}

}  // namespace
}  // namespace brids::dds
