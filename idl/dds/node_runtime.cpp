#include "idl/dds/node_runtime.hpp"

#include <pthread.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>

#include "idl/config/command_line.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/shared_memory.hpp"
#include "idl/wire/wire_types.hpp"

namespace brids::dds {

// The loader checks perception.beetle.entity_id against the wire's insect id (idl/config has no
// wire types): the two constants must be one.
static_assert(config::kInsectEntityId == static_cast<std::uint32_t>(wire::kInsectEntityId));

namespace {
// With security on, Cyclone refuses the participant when the identity or the signed
// documents do not verify: say which files to check rather than a bare return code.
Participant MakeParticipant(const Domain& domain, const std::string& name,
                            const config::LoadedConfig& loaded) {
  try {
    return Participant(domain, name);
  } catch (const DdsError& e) {
    if (!loaded.config.security().enabled()) throw;
    throw config::ConfigError(
        "security: participant '" + name + "' refused by DDS Security (" + e.what() +
        "): its certificate, governance.p7s or permissions.p7s in security.dir '" +
        loaded.Resolve(loaded.config.security().dir()).string() +
        "' does not verify against ca.cert.pem, or grants it nothing");
  }
}

std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(s * 1e9));
}
}  // namespace

NodeContext::NodeContext(config::LoadedConfig loaded, std::uint32_t domain_id,
                         std::string node_name, std::shared_ptr<spdlog::logger> log,
                         bool batch_writes)
    : loaded_(std::move(loaded)),
      node_name_(std::move(node_name)),
      log_(std::move(log)),
      batch_writes_(batch_writes),
      domain_(std::make_shared<const Domain>(
          domain_id, CycloneXml(loaded_.config, domain_id, SecurityFilesFor(loaded_, node_name_),
                                batch_writes))),
      participant_(MakeParticipant(*domain_, node_name_, loaded_)),
      stop_guard_(participant_) {}

NodeContext::NodeContext(const NodeContext& host, std::string node_name,
                         std::shared_ptr<spdlog::logger> log)
    : loaded_(host.loaded_),
      node_name_(std::move(node_name)),
      log_(std::move(log)),
      batch_writes_(host.batch_writes_),
      domain_(host.domain_),
      participant_(MakeParticipant(*domain_, node_name_, loaded_)),
      stop_guard_(participant_) {}

QosOptions NodeContext::qos_options() const {
  QosOptions options;
  options.liveliness_lease = Seconds(config().runtime().liveliness_lease_s());
  options.deadline = Seconds(config().runtime().pose_deadline_s());
  if (config().runtime().network().shared_memory()) options.history_depth = ShmReaderDepth(config());
  return options;
}

QosOptions NodeContext::WriterOptions(QosProfile profile, std::int32_t ownership_strength,
                                      std::string user_data) const {
  QosOptions options = qos_options();
  options.history_depth = ShmDepth(profile, options.history_depth);
  options.ownership_strength = ownership_strength;
  options.user_data = user_data.empty() ? writer_label_ : std::move(user_data);
  return options;
}

std::int32_t NodeContext::ShmDepth(QosProfile profile, std::int32_t depth) const {
  const bool latched = profile == QosProfile::kControl || profile == QosProfile::kLatched;
  if (!latched || !config().runtime().network().shared_memory()) return depth;
  return std::min(depth, kShmLatchedDepth);
}

bool NodeContext::PollUntilStopped(const std::function<bool()>& done) const {
  return internal::PollUntil([&] { return done() || StopRequested(); },
                             In(std::chrono::seconds(10)), std::chrono::milliseconds(2)) &&
         !StopRequested();
}

WaitSet NodeContext::MakeWaitSet() const {
  WaitSet waitset(participant_);
  waitset.Attach(stop_guard_);
  return waitset;
}

void NodeContext::RequestStop() {
  stop_.store(true);
  try {
    stop_guard_.Trigger();
  } catch (const DdsError&) {
    // Participant already gone: nothing left to wake.
  }
}

namespace internal {
namespace {

// SIGINT/SIGTERM are blocked in every thread (before Cyclone starts its threads) and
// received by one thread with sigwait, which may then safely call into DDS.
class SignalWatcher {
 public:
  SignalWatcher() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
    thread_ = std::thread([this] { Loop(); });
  }
  ~SignalWatcher() {
    exiting_.store(true);
    pthread_kill(thread_.native_handle(), SIGTERM);
    thread_.join();
  }
  void Bind(NodeContext* context) {
    std::lock_guard lock(mutex_);
    context_ = context;
    if (context_ != nullptr && received_ != 0) context_->RequestStop();
  }
  [[nodiscard]] int received() const { return received_.load(); }

 private:
  void Loop() {
    while (true) {
      int signal = 0;
      if (sigwait(&set_, &signal) != 0) continue;
      if (exiting_.load()) return;
      received_.store(signal);
      std::lock_guard lock(mutex_);
      if (context_ != nullptr) {
        context_->log().info("signal {} received, stopping", signal);
        context_->RequestStop();
      }
    }
  }

  sigset_t set_{};
  std::thread thread_;
  std::atomic<bool> exiting_{false};
  std::atomic<int> received_{0};
  std::mutex mutex_;
  NodeContext* context_ = nullptr;
};

// "<kind>-<id>" for a node of one agent or robot (--agent-id, --robot-id; --agent-ids: its
// list), as the launcher names it, so a node started by hand finds the same DDS Security
// identity.
std::string DefaultNodeName(std::string_view kind, CLI::App& app) {
  std::string name(kind);
  for (const char* flag : {"--agent-id", "--agent-ids", "--robot-id"}) {
    const CLI::Option* id = app.get_option_no_throw(flag);
    if (id != nullptr && id->count() > 0) return name + "-" + id->as<std::string>();
  }
  return name;
}

constexpr std::string_view kExitCodes =
    "0 ok; 1 runtime failure (logged); 2 usage or configuration error (one line "
    "naming the flag or file:line:col).";

std::string ProgramName(std::string_view kind, char** argv) {
  if (argv == nullptr || argv[0] == nullptr) return "brids_" + std::string(kind);
  const std::string path = argv[0];
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Examples (the node's, or a generic one), what the node's AddFlags put in the footer, and
// the exit codes.
void SetFooter(CLI::App& app, const NodeHooks& hooks, const std::string& program) {
  const std::string examples = hooks.examples.empty()
                                   ? program + " --config deploy/config/sim_local.pbtxt"
                                   : std::string(hooks.examples);
  config::SetHelpFooter(app, examples, kExitCodes, app.get_footer());
}

}  // namespace

int NodeMain(int argc, char** argv, const NodeHooks& hooks) {
  SignalWatcher signals;
  const std::string program = ProgramName(hooks.kind, argv);
  CLI::App app("BRIDS " + std::string(hooks.kind) + " node", program);
  CommonFlags flags;
  bool quiet = false;
  app.add_option("--config", flags.config_file, "deployment config (protobuf text format)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", flags.overrides, "config override dotted.path=value (repeatable)");
  app.add_option("--domain", flags.domain, "DDS domain id (overrides runtime.domain_id)")
      ->check(CLI::Range(0, 232));
  auto* level =
      app.add_option("--log-level", flags.log_level, "trace|debug|info|warn|error")
          ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.add_flag("-q,--quiet", quiet, "warnings and errors only (--log-level warn)")->excludes(level);
  app.add_option("--node-name", flags.node_name, "participant and log name");
  hooks.add_flags(app);
  SetFooter(app, hooks, program);
  if (const auto status = config::ParseCommandLine(app, argc, argv)) return *status;
  if (quiet) flags.log_level = "warn";

  const std::string name =
      flags.node_name.empty() ? DefaultNodeName(hooks.kind, app) : flags.node_name;
  auto log =
      std::make_shared<spdlog::logger>(name, std::make_shared<spdlog::sinks::stderr_sink_mt>());
  log->set_pattern("%H:%M:%S.%e %^%l%$ [%n] %v");
  log->set_level(spdlog::level::from_str(flags.log_level));
  log->flush_on(spdlog::level::trace);

  config::LoadedConfig loaded;
  try {
    loaded = flags.config_file.empty() ? config::ParseConfig("", "<defaults>", flags.overrides)
                                       : config::LoadConfig(flags.config_file, flags.overrides);
  } catch (const config::ConfigError& e) {
    log->error("{}", e.what());
    return 2;
  }
  const std::uint32_t domain = flags.domain >= 0 ? static_cast<std::uint32_t>(flags.domain)
                                                 : loaded.config.runtime().domain_id();
  if (loaded.config.runtime().network().shared_memory()) {
    // iceoryx would wait 60 s for a missing RouDi and then abort the process (shared_memory.hpp).
    try {
      RequireRouDi(kRouDiWait);
    } catch (const std::runtime_error& e) {
      log->error("{}", e.what());
      return 1;
    }
  }
  try {
    NodeContext context(std::move(loaded), domain, name, log, hooks.batch_writes);
    if (const CLI::Option* id = app.get_option_no_throw("--agent-id");
        id != nullptr && id->count() > 0) {
      context.set_writer_label(AgentLabel(id->as<std::int32_t>()));
    }
    signals.Bind(&context);
    log->info("{} {}, config {}", kNodeUpLine, domain,
              flags.config_file.empty() ? "<defaults>" : flags.config_file);
    int status = 0;
    try {
      status = hooks.run(context);
    } catch (...) {
      signals.Bind(nullptr);
      throw;
    }
    signals.Bind(nullptr);
    log->info("down: status {}", status);
    return status;
  } catch (const config::ConfigError& e) {
    log->error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    log->error("fatal: {}", e.what());
    return 1;
  }
}

}  // namespace internal
}  // namespace brids::dds
