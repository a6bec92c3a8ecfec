// brids_launch: starts a deployment from its text-format config (runtime.launch), supervises
// it and stops it. See deploy/launcher/README.md.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "deploy/launcher/launch_plan.hpp"
#include "deploy/launcher/roudi.hpp"
#include "deploy/launcher/supervisor.hpp"
#include "idl/config/command_line.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/shared_memory.hpp"

namespace {

// RouDi maps its segments and prints its ready line in well under a second on an idle machine.
constexpr std::chrono::seconds kRouDiReadyWait{20};

std::filesystem::path OwnDirectory() {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::current_path() : self.parent_path();
}

}  // namespace

int main(int argc, char** argv) {
  namespace launcher = brids::launcher;
  CLI::App app("brids_launch: start, supervise and stop a BRIDS deployment");
  std::string config_file;
  std::vector<std::string> overrides, only;
  std::string bin_dir = OwnDirectory().string();
  bool dry_run = false;
  app.add_option("--config", config_file, "deployment config (protobuf text format)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--set", overrides, "config override dotted.path=value, passed to every node");
  app.add_option("--only", only, "start a subset: agent:2 | agent | simulator,coordinator");
  app.add_option("--bin-dir", bin_dir, "where brids_<kind> executables are (default: mine)");
  app.add_flag("--dry-run", dry_run, "print the command lines and exit");
  brids::config::SetHelpFooter(
      app,
      "brids_launch --config deploy/config/sim_local.pbtxt\n"
      "brids_launch --config deploy/config/sim_local.pbtxt --set episode.episodes=2 --dry-run\n"
      "brids_launch --config deploy/config/two_machine_sim.pbtxt --only agent:2,agent:3",
      "0 the run ended well; 1 a node the run needs (an essential one, or the last agent) was "
      "given "
      "up; 2 bad flags or config (one line naming the file:line:col or flag); 3 the run ended but "
      "a node failed for good; 128+N stopped by signal N.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  try {
    const auto loaded = brids::config::LoadConfig(config_file, overrides);
    auto plan = launcher::BuildPlan(loaded.config, {config_file, overrides, bin_dir, only});
    if (dry_run) {
      for (const auto& child : plan) {
        std::cout << child.label << ":";
        for (const auto& a : child.argv) std::cout << " " << a;
        std::cout << "\n";
      }
      return launcher::kExitOk;
    }
    launcher::SupervisorOptions options;
    options.grace = std::chrono::milliseconds(
        static_cast<long>(loaded.config.runtime().launch().grace_period_s() * 1000));
    // Shared memory: iceoryx's RouDi first (ready before any node registers), stopped last.
    std::unique_ptr<launcher::RouDiProcess> roudi;
    if (loaded.config.runtime().network().shared_memory()) {
      if (brids::dds::RouDiRunning()) {
        std::cerr << "[launch] shared memory: an iceoryx RouDi already runs on this machine ("
                  << brids::dds::kRouDiSocket
                  << "); the nodes use it, and this launcher neither started it nor stops it\n";
      } else {
        roudi = launcher::RouDiProcess::Start("iox-roudi", kRouDiReadyWait);
        std::cerr << "[launch] shared memory: iceoryx RouDi ready (pid " << roudi->pid()
                  << ", config " << (roudi->dir() / "roudi.toml").string() << ")\n";
        options.watch = [&roudi]() -> std::optional<std::string> {
          const auto why = roudi->Exited();
          if (!why) return std::nullopt;
          return "iceoryx RouDi (pid " + std::to_string(roudi->pid()) + ") " + *why +
                 ": the nodes' shared memory is gone";
        };
      }
    }
    launcher::Supervisor supervisor(std::move(plan), options);
    supervisor.HandleSignals();
    const int status = supervisor.Run();
    if (roudi) {
      roudi->Stop(launcher::RouDiProcess::kStopGrace);
      std::cerr << "[launch] shared memory: iceoryx RouDi (pid " << roudi->pid() << ") stopped\n";
    }
    return status;
  } catch (const brids::config::ConfigError& e) {
    std::cerr << "[launch] " << e.what() << "\n";
    return launcher::kExitUsage;
  } catch (const launcher::RouDiError& e) {
    std::cerr << "[launch] " << e.what() << "\n";
    return launcher::kExitEssentialFailed;
  } catch (const launcher::PlanError& e) {
    std::cerr << "[launch] " << config_file << ": " << e.what() << "\n";
    return launcher::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "[launch] " << e.what() << "\n";
    return launcher::kExitEssentialFailed;
  }
}
