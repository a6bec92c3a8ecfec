// brids_recorder: subscribes to every BRIDS topic (or --topics) and writes each sample it
// receives to an MCAP recording (session.hpp): the sample's CDR bytes as Cyclone carried them
// (RawReader, never decoded), its receive time as log time and its source timestamp as publish
// time, one channel per topic with the IDL of its type as schema.
//
// It reads with each topic's own QoS profile (the one table, idl/dds/qos_profiles.hpp), with a
// deep keep-last history so nothing a fast writer publishes is replaced before it is taken;
// transient-local topics (episode control, e-stop, statistics, Q-tables, merged tables,
// episode records) reach it even when it joins late. Samples taken together are written in
// source-timestamp order; the open chunk is written and flushed every --flush-ms, so a kill
// loses at most that much: the file then opens up to its last whole chunk. On a stop request
// (SIGINT/SIGTERM) it writes the summary and footer. Whenever the
// writers it is matched with change, it logs their count per topic ("writers: brids/pose 1,
// ..."): a script can wait for that line before starting a run it must record from its start.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "deploy/recorder/session.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/raw_cdr.hpp"

namespace brids::record {

class RecorderNode {
 public:
  static constexpr std::string_view kKind = "recorder";
  static constexpr std::string_view kExamples =
      "brids_recorder --config deploy/config/sim_local.pbtxt --output out/session.mcap\n"
      "brids_recorder --domain 7 -o pose.mcap --topics brids/pose,brids/frame\n";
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
    std::uint32_t topic;
    std::int64_t receive_unix_ns;
    dds::RawSample sample;
  };
  struct Channel {
    std::string name;
    std::uint32_t index = 0;
    std::uint64_t count = 0;
    std::unique_ptr<dds::RawReader> reader;
    std::uint32_t writers_seen = 0;  // as last reported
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
  std::unique_ptr<SessionWriter> out_;
};

}  // namespace brids::record
