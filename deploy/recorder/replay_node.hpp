// brids_replay RECORDING: publishes a recorded session (an MCAP file of brids_recorder) back
// into a DDS domain, each message's recorded CDR bytes unchanged (RawWriter: bit for bit what
// was on the bus, stamped with the time of the replay, or with --source-time recorded the
// source timestamp each sample carried when it was recorded), in the recorded order, at the recorded
// pace (the spacing of the log times) (--speed 1, the default), X times faster (--speed X) or as
// fast as the writers go (--fast), so a viewer, a tracker comparison or a new coordinator strategy
// can run on a past session. Each topic is written with its own QoS profile, so the nodes read it
// exactly as they read a live run. --wait-readers N holds the first sample until N readers match
// every replayed topic (or those of --wait-topics); after the last sample the writers stay up for
// --linger seconds (transient-local topics keep serving late joiners).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "deploy/recorder/session.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/raw_cdr.hpp"

namespace brids::record {

class ReplayNode {
 public:
  static constexpr std::string_view kKind = "replay";
  static constexpr std::string_view kExamples =
      "brids_replay out/session.mcap --config deploy/config/sim_local.pbtxt --domain 5\n"
      "brids_replay out/session.mcap --speed 4 --topics brids/pose,brids/frame\n"
      "brids_replay out/session.mcap --fast --wait-readers 1 --linger 10\n"
      "brids_replay out/session.mcap --source-time recorded --domain 7\n";
  struct Flags {
    std::string log;
    double speed = 1.0;
    bool fast = false;
    std::vector<std::string> topics;
    unsigned wait_readers = 0;
    std::vector<std::string> wait_topics;  // empty = every replayed topic
    double wait_timeout_s = 30;
    double linger_s = 1.0;
    bool recorded_source_time = false;  // --source-time recorded
  };
  static void AddFlags(CLI::App& app, Flags& flags);
  ReplayNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  struct Channel {
    std::string name;
    std::uint64_t count = 0;
    std::unique_ptr<dds::RawWriter> writer;
  };
  template <typename T>
  void Publish(const dds::TopicDef<T>& topic, std::uint32_t index);
  // Sleeps until 'until' (false when a stop was requested).
  bool SleepUntil(dds::Deadline until);

  dds::NodeContext& ctx_;
  Flags flags_;
  SessionContents contents_;
  std::vector<std::unique_ptr<Channel>> by_index_;  // by topic index; null = not replayed
  dds::WaitSet waitset_;
};

}  // namespace brids::record
