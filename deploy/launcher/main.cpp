// brids_launch: starts a deployment from its text-format config (runtime.launch), supervises
// it and stops it. See deploy/launcher/README.md.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "deploy/launcher/launch_plan.hpp"
#include "deploy/launcher/supervisor.hpp"
#include "idl/config/config_loader.hpp"

namespace {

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : launcher::kExitUsage;
  }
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
    launcher::Supervisor supervisor(std::move(plan), options);
    supervisor.HandleSignals();
    return supervisor.Run();
  } catch (const brids::config::ConfigError& e) {
    std::cerr << "[launch] " << e.what() << "\n";
    return launcher::kExitUsage;
  } catch (const launcher::PlanError& e) {
    std::cerr << "[launch] " << config_file << ": " << e.what() << "\n";
    return launcher::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "[launch] " << e.what() << "\n";
    return launcher::kExitEssentialFailed;
  }
}
