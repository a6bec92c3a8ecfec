// dds::StepDelivery and Reader::OnDataAvailable in one process (a writer in this process
// delivers on its own thread, inside the same on_data_available a remote one would reach on
// Cyclone's receive thread). Domain id 3, loopback-only.
#include "idl/dds/step_delivery.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <sstream>

#include "idl/dds/topics.hpp"

namespace brids::dds {
namespace {

using namespace std::chrono_literals;

struct Node {
  Node()
      : log(std::make_shared<spdlog::logger>(
            "step-test", std::make_shared<spdlog::sinks::ostream_sink_mt>(text))),
        ctx(config::ParseConfig("", "<defaults>", {"runtime.domain_id=3"}), 3, "step-test", log) {}
  std::ostringstream text;
  std::shared_ptr<spdlog::logger> log;
  NodeContext ctx;
};

wire::Frame FrameNumber(std::uint32_t n) {
  wire::Frame f;
  f.episode = 1;
  f.number = n;
  return f;
}

TEST(StepDelivery, TheStepRunsInTheListenerAndTakesTheSample) {
  Node node;
  StepDelivery delivery(node.ctx, true);
  auto reader = node.ctx.MakeReader(kFrameTopic);
  auto writer = node.ctx.MakeWriter(kFrameTopic);
  std::vector<std::uint32_t> taken;
  bool inside = false;
  delivery.Listen(reader, [&] {
    inside = StepDelivery::OnReceiveThread();
    for (const auto& s : reader.Take()) taken.push_back(s.data.number);
  });
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write(FrameNumber(7));
  ASSERT_TRUE(internal::PollUntil([&] { return !taken.empty(); }, In(5s), 1ms));
  EXPECT_EQ(taken, std::vector<std::uint32_t>{7});
  EXPECT_TRUE(inside);
  EXPECT_FALSE(StepDelivery::OnReceiveThread());  // only inside the step
  EXPECT_FALSE(delivery.listener_thread().empty());
  EXPECT_FALSE(delivery.TakeHandOff());
  delivery.Stop();
  writer.Write(FrameNumber(8));  // no listener any more: the sample stays for a Take
  ASSERT_TRUE(reader.WaitForData(In(5s)));
  EXPECT_EQ(taken, std::vector<std::uint32_t>{7});
}

TEST(StepDelivery, AStepFindingTheStateHeldHandsItToTheMainThread) {
  Node node;
  StepDelivery delivery(node.ctx, true);
  auto reader = node.ctx.MakeReader(kFrameTopic);
  auto writer = node.ctx.MakeWriter(kFrameTopic);
  WaitSet waitset = node.ctx.MakeWaitSet();
  delivery.AttachTo(waitset);
  int steps = 0;
  delivery.Listen(reader, [&] { ++steps; });
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  {
    const auto lock = delivery.Lock();  // the main thread holds the state
    writer.Write(FrameNumber(1));
    EXPECT_TRUE(waitset.Wait(In(5s)));  // woken by the hand-off
    EXPECT_TRUE(delivery.TakeHandOff());
    EXPECT_FALSE(delivery.TakeHandOff());  // once
  }
  EXPECT_EQ(steps, 0);
  EXPECT_EQ(reader.Take().size(), 1u);  // the sample is left for the main thread
}

TEST(StepDelivery, AListenerThatThrowsStopsTheNodeNamingTheTopic) {
  Node node;
  StepDelivery delivery(node.ctx, true);
  auto reader = node.ctx.MakeReader(kFrameTopic);
  auto writer = node.ctx.MakeWriter(kFrameTopic);
  delivery.Listen(reader, [] { throw std::runtime_error("bad frame"); });
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write(FrameNumber(1));
  ASSERT_TRUE(internal::PollUntil([&] { return delivery.failed(); }, In(5s), 1ms));
  EXPECT_TRUE(node.ctx.StopRequested());
  EXPECT_NE(node.text.str().find("listener on brids/frame: bad frame; stopping (exit 1)"),
            std::string::npos)
      << node.text.str();
}

TEST(StepDelivery, WaitsetDeliveryRegistersNoListener) {
  Node node;
  StepDelivery delivery(node.ctx, false);
  auto reader = node.ctx.MakeReader(kFrameTopic);
  auto writer = node.ctx.MakeWriter(kFrameTopic);
  int steps = 0;
  delivery.Listen(reader, [&] { ++steps; });
  ASSERT_TRUE(writer.WaitForReaders(1, In(5s)));
  writer.Write(FrameNumber(1));
  ASSERT_TRUE(reader.WaitForData(In(5s)));
  EXPECT_EQ(steps, 0);
}

// What a listener writes on must never wait for acknowledgements: the nodes' pose, frame and
// action writers keep last (Cyclone does not throttle those); a keep-all writer would.
TEST(StepDelivery, TheWritersAListenerUsesNeverThrottle) {
  Node node;
  EXPECT_TRUE(node.ctx.MakeWriter(kPoseTopic).NeverThrottles());
  EXPECT_TRUE(node.ctx.MakeWriter(kFrameTopic).NeverThrottles());
  EXPECT_TRUE(node.ctx.MakeWriter(kActionTopic).NeverThrottles());
  Qos keep_all = MakeQos(QosProfile::kFrame, {});
  dds_qset_history(keep_all.get(), DDS_HISTORY_KEEP_ALL, 0);
  const dds_entity_t topic = internal::CreateTopic(node.ctx.participant().handle(),
                                                   WireTraits<wire::Frame>::Descriptor(),
                                                   "test/keep_all", QosProfile::kFrame, {});
  const dds_entity_t w = dds_create_writer(node.ctx.participant().handle(), topic, keep_all.get(),
                                           nullptr);
  ASSERT_GT(w, 0);
  EXPECT_FALSE(internal::KeepsLast(w));
  dds_delete(w);
  dds_delete(topic);
}

}  // namespace
}  // namespace brids::dds
