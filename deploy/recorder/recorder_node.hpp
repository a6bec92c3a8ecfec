// brids_recorder: subscribes to every BRIDS topic (or --topics) and writes each sample it
// receives to a session log (log_format.hpp, idl/record/log.proto) with its receive time.
//
// It reads with each topic's own QoS profile (the one table, idl/dds/qos_profiles.hpp), with a
// deep keep-last history so nothing a fast writer publishes is replaced before it is taken;
// transient-local topics (episode control, e-stop, statistics, Q-tables, merged tables,
// episode records) reach it even when it joins late. Samples taken together are written in
// source-timestamp order; frames are flushed every --flush-ms, so a kill loses at most that
// much and leaves at worst one torn frame, which readers skip with a warning. Whenever the
// writers it is matched with change, it logs their count per topic ("writers: brids/pose 1,
// ..."): a script can wait for that line before starting a run it must record from its start.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "deploy/recorder/log_format.hpp"
#include "idl/dds/node_runtime.hpp"

namespace brids::record {

class RecorderNode {
 public:
  static constexpr std::string_view kKind = "recorder";
  static constexpr std::string_view kExamples =
      "brids_recorder --config deploy/config/sim_local.pbtxt --output out/session.log\n"
      "brids_recorder --domain 7 -o pose.log --topics brids/pose,brids/frame\n";
  struct Flags {
    std::string output;
    std::vector<std::string> topics;  // empty = every topic
    int flush_ms = 200;
    int history = 1000;  // keep-last depth of each reader
  };
  static void AddFlags(CLI::App& app, Flags& flags);
  RecorderNode(dds::NodeContext& ctx, const Flags& flags);
  int Run();

 private:
  struct Pending {
    std::int64_t source_timestamp_ns;
    LoggedSample sample;
  };
  struct Channel {
    std::string name;
    std::uint32_t index = 0;
    std::uint64_t count = 0;
    std::shared_ptr<void> reader;
    std::function<std::size_t(std::vector<Pending>&)> take;  // returns how many it took
    std::function<std::uint32_t()> writers;                  // matched writers now
    std::uint32_t writers_seen = 0;                          // as last reported
  };
  template <typename T>
  void Subscribe(const dds::TopicDef<T>& topic, std::uint32_t index);
  // Takes everything available and writes it; the number of samples written.
  std::size_t Drain();
  // Logs the matched writers of every topic when any count changed since the last report.
  void ReportWriters();

  dds::NodeContext& ctx_;
  Flags flags_;
  dds::WaitSet waitset_;
  std::vector<Channel> channels_;
  std::unique_ptr<LogWriter> log_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace brids::record
