// The shared node runtime: every BRIDS executable's main is one line,
//
//   int main(int argc, char** argv) { return brids::dds::RunNode<SimulatorNode>(argc, argv); }
//
// RunNode owns the command line (CLI11), config loading, the Cyclone XML generated from the
// config (cyclone_xml.hpp), the Domain and Participant, SIGINT/SIGTERM, and logging.
//
// Common flags:
//   --config FILE         deployment config (text format); without it, schema defaults
//   --set dotted=value    config override, repeatable, applied in order (ApplyOverride)
//   --domain N            overrides runtime.domain_id
//   --log-level L         trace|debug|info|warn|error (default info)
//   --node-name NAME      participant / log name (default: the node's kKind, plus
//                         "-<agent id>" when the node adds such a flag and sets it)
//   -q, --quiet           warnings and errors only (same as --log-level warn)
//   -h, --help            usage, the node's examples and the exit codes
//
// A node type N provides:
//   static constexpr std::string_view kKind = "simulator";
//   static constexpr std::string_view kExamples =          (optional: one command a line;
//       "brids_simulator --config deploy/config/sim_local.pbtxt\n";   default: --config F)
//   static constexpr bool kBatchWrites = true;               (optional, default false: the
//       writers of MakeQueuedWriter queue their writes until Writer::Flush, see CycloneXml;
//       those of MakeWriter still send every write at once)
//   struct Flags { ... };                                    (optional)
//   static void AddFlags(CLI::App& app, Flags& flags);       (optional, with Flags)
//   N(NodeContext& context, const Flags& flags);   or   N(NodeContext& context);
//   int Run();  // the node's loop; returns its exit status. It must return promptly once
//               // context.StopRequested() (wait on a WaitSet from context.MakeWaitSet(),
//               // which wakes on the stop guard).
//
// Exit status of RunNode (printed by --help): what Run() returned (0 ok); 2 for a usage or
// configuration error (one line on stderr naming the flag, or file:line:col, and what to fix);
// 1 for an exception escaping the node (logged on one line), or when
// runtime.network.shared_memory is on and no iceoryx RouDi answers within kRouDiWait (checked
// before the participant exists: shared_memory.hpp). Destroying the node then the
// participant disposes every instance it wrote.
#pragma once

#include <spdlog/logger.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "idl/dds/entities.hpp"

namespace brids::dds {

// How long a node with runtime.network.shared_memory waits for RouDi before it exits 1 (a
// launcher that has just started RouDi has waited for it to be ready already).
inline constexpr std::chrono::milliseconds kRouDiWait{2000};

// The start of the info line a node logs once its DDS domain and participant exist ("up: domain
// 58, config ..."): its participant index and ports are taken then. brids_launch waits for it
// before it starts the nodes off the frame's path (deploy/launcher/supervisor.hpp "Start order").
inline constexpr std::string_view kNodeUpLine = "up: domain";

struct CommonFlags {
  std::string config_file;
  std::vector<std::string> overrides;
  int domain = -1;  // -1: from the config
  std::string log_level = "info";
  std::string node_name;
};

class NodeContext {
 public:
  // Builds the domain (XML from loaded.config().runtime().network(); 'batch_writes' as in
  // CycloneXml) and the participant. 'domain_id' overrides the config's. Throws DdsError /
  // std::invalid_argument.
  NodeContext(config::LoadedConfig loaded, std::uint32_t domain_id, std::string node_name,
              std::shared_ptr<spdlog::logger> log, bool batch_writes = false);
  // One more participant of this process on 'host''s domain, with its config and a logger of
  // its own (brids_agent --agent-ids: one participant per learner). It has its own stop: the
  // signals reach the host only, whose node calls RequestStop() here.
  NodeContext(const NodeContext& host, std::string node_name, std::shared_ptr<spdlog::logger> log);
  NodeContext(const NodeContext&) = delete;
  NodeContext& operator=(const NodeContext&) = delete;

  [[nodiscard]] const config::Config& config() const { return loaded_.config; }
  [[nodiscard]] const config::LoadedConfig& loaded_config() const { return loaded_; }
  [[nodiscard]] const std::string& node_name() const { return node_name_; }
  // The label (QosOptions::user_data) of every writer MakeWriter makes: AgentLabel(N) for the
  // node of agent N (--agent-id N), so that readers tell its writers from anyone else's
  // (WriterLiveness); "" for other nodes.
  [[nodiscard]] const std::string& writer_label() const { return writer_label_; }
  void set_writer_label(std::string label) { writer_label_ = std::move(label); }
  [[nodiscard]] spdlog::logger& log() const { return *log_; }
  [[nodiscard]] const Participant& participant() const { return participant_; }
  [[nodiscard]] std::uint32_t domain_id() const { return domain_->id(); }

  // QoS options from runtime: liveliness lease, pose deadline; with
  // runtime.network.shared_memory also a reader's keep-last depth of ShmReaderDepth (Cyclone
  // 0.10 sizes a reader's iceoryx queue by it: shared_memory.hpp), and writers keep as many:
  // every entity of a topic in one participant must give the topic the same QoS.
  [[nodiscard]] QosOptions qos_options() const;
  // With shared memory, a transient-local profile's depth is at most kShmLatchedDepth on readers
  // and writers alike (shared_memory.hpp); else 'depth' unchanged.
  [[nodiscard]] std::int32_t ShmDepth(QosProfile profile, std::int32_t depth) const;

  // 'history_depth': samples kept per instance (0 = the profile's), e.g. so that a bad sample
  // of an instance does not replace a good one not yet taken; with shared memory at least
  // ShmReaderDepth.
  template <WireType T>
  Reader<T> MakeReader(const TopicDef<T>& topic, std::int32_t history_depth = 0) const {
    QosOptions options = qos_options();
    options.history_depth =
        ShmDepth(topic.profile, std::max(options.history_depth, history_depth));
    return Reader<T>(participant_, topic, options);
  }
  // 'ownership_strength' matters for brids/action only. 'user_data' "" = writer_label(). Every
  // write is sent at once, also in a process that batches its writes (kBatchWrites).
  template <WireType T>
  Writer<T> MakeWriter(const TopicDef<T>& topic, std::int32_t ownership_strength = 0,
                       std::string user_data = {}) const {
    return Writer<T>(participant_, topic, WriterOptions(topic.profile, ownership_strength, std::move(user_data)),
                     batch_writes_);
  }
  // The same, but in a process that batches its writes its samples wait for Writer::Flush, so
  // what the node writes together leaves as one datagram per reader (elsewhere: as MakeWriter).
  template <WireType T>
  Writer<T> MakeQueuedWriter(const TopicDef<T>& topic, std::int32_t ownership_strength = 0,
                             std::string user_data = {}) const {
    return Writer<T>(participant_, topic, WriterOptions(topic.profile, ownership_strength, std::move(user_data)),
                     false);
  }
  // Before a node's first write of a run: waits until 'writer' is matched by 'deployment'
  // readers (the nodes of the run that read it) plus runtime.observers (recorders, viewers
  // that must see the run from its first sample), for up to 10 s or a stop. A volatile sample
  // written earlier never reaches a reader that matches later. False (with a warning naming
  // the topic) when they did not all come. 'observers_read_it' false: a topic the observers do
  // not read (brids/frame_sampled), 'deployment' readers only.
  template <WireType T>
  bool AwaitReaders(const Writer<T>& writer, std::uint32_t deployment,
                    bool observers_read_it = true) const {
    const std::uint32_t want =
        deployment + (observers_read_it ? config().runtime().observers() : 0);
    if (PollUntilStopped([&] { return writer.Matched().current >= want; })) return true;
    log().warn("{}: {} of {} readers matched{}; writing anyway", writer.topic_name(),
               writer.Matched().current, want,
               observers_read_it
                   ? " (runtime.observers = " + std::to_string(config().runtime().observers()) + ")"
                   : std::string());
    return false;
  }
  // The same for a reader and the deployment's writers of its topic.
  template <WireType T>
  bool AwaitWriters(const Reader<T>& reader, std::uint32_t deployment) const {
    if (PollUntilStopped([&] { return reader.Matched().current >= deployment; })) return true;
    log().warn("{}: {} of {} writers matched; going on", reader.topic_name(),
               reader.Matched().current, deployment);
    return false;
  }
  // A WaitSet with the stop guard already attached.
  [[nodiscard]] WaitSet MakeWaitSet() const;

  // True once SIGINT/SIGTERM arrived or RequestStop() was called.
  [[nodiscard]] bool StopRequested() const { return stop_.load(); }
  // Thread-safe; wakes every WaitSet made by MakeWaitSet().
  void RequestStop();

 private:
  // Polls 'done' until it holds (true), 10 s pass or a stop is requested (false).
  bool PollUntilStopped(const std::function<bool()>& done) const;
  [[nodiscard]] QosOptions WriterOptions(QosProfile profile, std::int32_t ownership_strength,
                                         std::string user_data) const;

  config::LoadedConfig loaded_;
  std::string node_name_;
  std::string writer_label_;
  std::shared_ptr<spdlog::logger> log_;
  bool batch_writes_;                     // the process's Cyclone XML batches writes
  std::shared_ptr<const Domain> domain_;  // shared by the contexts of one process
  Participant participant_;
  GuardCondition stop_guard_;
  std::atomic<bool> stop_{false};
};

namespace internal {
struct NodeHooks {
  std::string_view kind;
  std::string_view examples;  // "" = a generic one
  std::function<void(CLI::App&)> add_flags;
  std::function<int(NodeContext&)> run;  // constructs the node and runs it
  bool batch_writes = false;
};
int NodeMain(int argc, char** argv, const NodeHooks& hooks);

template <typename N>
concept HasFlags = requires {
  typename N::Flags;
};
template <typename N>
constexpr std::string_view ExamplesOf() {
  if constexpr (requires { N::kExamples; }) {
    return N::kExamples;
  } else {
    return {};
  }
}
template <typename N>
constexpr bool BatchWritesOf() {
  if constexpr (requires { N::kBatchWrites; }) {
    return N::kBatchWrites;
  } else {
    return false;
  }
}
}  // namespace internal

template <typename N>
int RunNode(int argc, char** argv) {
  if constexpr (internal::HasFlags<N>) {
    auto flags = std::make_shared<typename N::Flags>();
    return internal::NodeMain(
        argc, argv,
        {N::kKind, internal::ExamplesOf<N>(), [flags](CLI::App& app) { N::AddFlags(app, *flags); },
         [flags](NodeContext& context) {
           N node(context, static_cast<const typename N::Flags&>(*flags));
           return node.Run();
         },
         internal::BatchWritesOf<N>()});
  } else {
    return internal::NodeMain(argc, argv,
                              {N::kKind, internal::ExamplesOf<N>(), [](CLI::App&) {},
                               [](NodeContext& context) {
                                 N node(context);
                                 return node.Run();
                               },
                               internal::BatchWritesOf<N>()});
  }
}

}  // namespace brids::dds
