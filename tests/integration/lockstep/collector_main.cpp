// brids_lockstep_collector: a BRIDS node (same flags, same generated Cyclone XML as every
// node) that collects a lockstep run's episode records and merged tables and writes them
// exactly (hex floats) to --out once every episode of the config is in (or, at --timeout-s,
// whatever did arrive). For scenarios where
// the test process cannot itself join the domain (another network namespace).
// Exit status: 0 complete, 1 not complete within --timeout-s, 0 as well when stopped.
#include <chrono>
#include <filesystem>
#include <fstream>

#include "idl/dds/node_runtime.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace {

class CollectorNode {
 public:
  static constexpr std::string_view kKind = "collector";
  struct Flags {
    std::string out;
    double timeout_s = 120;
  };
  static void AddFlags(CLI::App& app, Flags& f) {
    app.add_option("--out", f.out, "file for the collected results")->required();
    app.add_option("--timeout-s", f.timeout_s, "give up after this long");
  }
  CollectorNode(brids::dds::NodeContext& ctx, const Flags& flags)
      : ctx_(ctx), flags_(flags), collector_(ctx.participant()) {}

  int Run() {
    const auto& episode = ctx_.config().episode();
    const auto deadline = brids::dds::In(
        std::chrono::milliseconds(static_cast<long long>(flags_.timeout_s * 1000.0)));
    while (!ctx_.StopRequested() && brids::dds::Clock::now() < deadline) {
      if (collector_.WaitComplete(episode.episodes(), episode.agents(),
                                  brids::dds::In(std::chrono::milliseconds(200)))) {
        Write();
        return 0;
      }
    }
    Write();  // what did arrive (perhaps nothing: the security scenario checks that)
    return ctx_.StopRequested() ? 0 : 1;
  }

 private:
  void Write() {
    const std::string tmp = flags_.out + ".tmp";
    std::ofstream(tmp) << brids::lockstep::Serialize(collector_.collected());
    std::filesystem::rename(tmp, flags_.out);
    ctx_.log().info("collected {} episodes, {} merged tables",
                    collector_.collected().records.size(), collector_.collected().merged.size());
  }

  brids::dds::NodeContext& ctx_;
  Flags flags_;
  brids::lockstep::Collector collector_;
};

}  // namespace

int main(int argc, char** argv) { return brids::dds::RunNode<CollectorNode>(argc, argv); }
