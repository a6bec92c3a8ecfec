// brids_dds_probe: a tiny real node on the runtime, for integration tests and for checking a
// deployment by hand.
//   --publish-all K   writes one sample of every topic, filled from K by the pattern that
//                     tests/integration/dds/independent_reader.c checks, then keeps the
//                     writers alive until stopped (or --linger seconds);
//   --repeat-ms P     re-publishes everything every P ms while it lingers;
//   --action-strength S  ownership strength of the action writer (default K), e.g. to
//                     outrank the learners as an intruder would;
//   --wait-readers N  before publishing, waits (up to 10 s) until N readers match each
//                     volatile topic (the latched ones reach late joiners anyway).
// Exits 0 when stopped by SIGINT/SIGTERM or when --linger ends.
#include <algorithm>
#include <chrono>

#include "idl/dds/node_runtime.hpp"

namespace brids::dds {
namespace {

template <typename T>
std::vector<T> Ramp(int k, T scale) {
  std::vector<T> v;
  for (int i = 0; i < k + 3; ++i) v.push_back(static_cast<T>(k * 1000 + i) * scale);
  return v;
}

class ProbeNode {
 public:
  static constexpr std::string_view kKind = "probe";
  struct Flags {
    int publish_all = 1;
    unsigned wait_readers = 0;
    double linger_s = 3600;
    int repeat_ms = 0;
    int action_strength = -1;
  };
  static void AddFlags(CLI::App& app, Flags& flags) {
    app.add_option("--publish-all", flags.publish_all, "pattern value K")->check(CLI::Range(1, 99));
    app.add_option("--wait-readers", flags.wait_readers, "readers of brids/pose to wait for");
    app.add_option("--linger", flags.linger_s, "seconds to stay up after publishing");
    app.add_option("--repeat-ms", flags.repeat_ms, "re-publish everything this often (0 = once)")
        ->check(CLI::Range(0, 60000));
    app.add_option("--action-strength", flags.action_strength,
                   "ownership strength of its brids/action writer (default K)")
        ->check(CLI::Range(0, 1000000));
  }
  ProbeNode(NodeContext& context, const Flags& flags) : context_(context), flags_(flags) {}

  int Run() {
    const int k = flags_.publish_all;
    const double d = k + 0.5;
    const std::string s = "brids-" + std::to_string(k);
    auto pose = context_.MakeWriter(kPoseTopic);
    auto frame = context_.MakeWriter(kFrameTopic);
    auto frame_sampled = context_.MakeWriter(kFrameSampledTopic);
    auto truth = context_.MakeWriter(kTruthTopic);
    auto action =
        context_.MakeWriter(kActionTopic, flags_.action_strength >= 0 ? flags_.action_strength : k);
    auto estop = context_.MakeWriter(kEStopTopic);
    auto episode = context_.MakeWriter(kEpisodeTopic);
    auto op = context_.MakeWriter(kOperatorTopic);
    auto stats = context_.MakeWriter(kEpisodeStatsTopic);
    auto qtable = context_.MakeWriter(kQTableTopic);
    auto merged = context_.MakeWriter(kMergedQTableTopic);
    auto record = context_.MakeWriter(kEpisodeRecordTopic);
    auto telemetry = context_.MakeWriter(kTelemetryTopic);
    if (flags_.wait_readers > 0) {
      const auto deadline = In(std::chrono::seconds(10));
      const bool matched = pose.WaitForReaders(flags_.wait_readers, deadline) &&
                           frame.WaitForReaders(flags_.wait_readers, deadline) &&
                           frame_sampled.WaitForReaders(flags_.wait_readers, deadline) &&
                           truth.WaitForReaders(flags_.wait_readers, deadline) &&
                           action.WaitForReaders(flags_.wait_readers, deadline) &&
                           op.WaitForReaders(flags_.wait_readers, deadline) &&
                           telemetry.WaitForReaders(flags_.wait_readers, deadline);
      if (!matched) {
        context_.log().error("the volatile topics did not get {} readers within 10 s",
                             flags_.wait_readers);
        return 3;
      }
    }
    const auto publish = [&] {
      const auto ku = static_cast<std::uint32_t>(k);
      pose.Write({k, wire::EntityKind::kRobot, d, -d, 0.25, ku, ku, k, wire::PoseSource::kSim, 1});
      truth.Write({wire::kInsectEntityId, wire::EntityKind::kInsect, d, d, 0.5, ku, ku, k,
                   wire::PoseSource::kSim, 1});
      frame.Write({ku, ku + 1, k, 4, true, false});
      frame_sampled.Write({ku, ku + 1, k, 4, true, false});
      action.Write({k, ku, ku, k % 8, d, d * 2, {true, false, true, false, true}, k});
      estop.Write({k, true, s, k});
      episode.Write({ku, wire::EpisodePhase::kEnd, 1000u + ku, s, k, {}});
      op.Write({wire::OperatorCommandKind::kAbortEpisode, k, k});
      stats.Write({k, ku, 500, d, 0.5, d, d, d, d, -d});
      qtable.Write({k, ku, ku, 3, Ramp<double>(k, 0.5), Ramp<std::uint32_t>(k, 1)});
      merged.Write({k, ku, s, Ramp<std::int32_t>(k, 1), Ramp<double>(k, 0.25), ku, 3,
                    Ramp<double>(k, -1.0)});
      record.Write({ku,
                    true,
                    ku * 10,
                    500,
                    d,
                    Ramp<std::int32_t>(k, 1),
                    {{k, 0.5, 0.25}, {k + 1, 0.75, 0.75}},
                    s,
                    7,
                    {}});
      telemetry.Write({k, wire::LinkState::kUp, d, 3.5, {0, 1, 2, 3, 4, 5, 6, 7}, -k, k, k});
    };
    publish();
    context_.log().info("published every topic with pattern {}", k);

    WaitSet waitset = context_.MakeWaitSet();
    const auto end = In(std::chrono::milliseconds(static_cast<long>(flags_.linger_s * 1000)));
    while (!context_.StopRequested() && Clock::now() < end) {
      if (flags_.repeat_ms == 0) {
        waitset.Wait(end);
      } else {
        waitset.Wait(std::min(end, In(std::chrono::milliseconds(flags_.repeat_ms))));
        if (!context_.StopRequested()) publish();
      }
    }
    return 0;
  }

 private:
  NodeContext& context_;
  Flags flags_;
};

}  // namespace
}  // namespace brids::dds

int main(int argc, char** argv) { return brids::dds::RunNode<brids::dds::ProbeNode>(argc, argv); }
