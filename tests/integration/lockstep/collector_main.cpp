// brids_lockstep_collector: a BRIDS node (same flags, same generated Cyclone XML as every
// node) that collects a lockstep run's episode records and merged tables and writes them
// exactly (hex floats) to --out once every episode of the config is in (or, at --timeout-s,
// whatever did arrive). For scenarios where
// the test process cannot itself join the domain (another network namespace), or must join it
// as a node with its own identity (DDS Security). With --observe it also reads every topic the
// nodes wait for runtime.observers on (brids/episode, pose, frame, action; what arrives there
// is dropped), so a run with runtime.observers=1 starts once the collector is matched.
// Exit status: 0 complete, 1 not complete within --timeout-s, 0 as well when stopped.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>

#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace {

class CollectorNode {
 public:
  static constexpr std::string_view kKind = "collector";
  struct Flags {
    std::string out;
    double timeout_s = 120;
    bool observe = false;
  };
  static void AddFlags(CLI::App& app, Flags& f) {
    app.add_option("--out", f.out, "file for the collected results")->required();
    app.add_option("--timeout-s", f.timeout_s, "give up after this long");
    app.add_flag("--observe", f.observe,
                 "also read brids/episode, pose, frame and action: count as one of "
                 "runtime.observers");
  }
  CollectorNode(brids::dds::NodeContext& ctx, const Flags& flags)
      : ctx_(ctx), flags_(flags), collector_(ctx.participant()) {
    if (flags.observe) {
      episodes_.emplace(ctx.MakeReader(brids::dds::kEpisodeTopic));
      poses_.emplace(ctx.MakeReader(brids::dds::kPoseTopic));
      frames_.emplace(ctx.MakeReader(brids::dds::kFrameTopic));
      actions_.emplace(ctx.MakeReader(brids::dds::kActionTopic));
    }
  }

  int Run() {
    const auto& episode = ctx_.config().episode();
    const auto deadline = brids::dds::In(
        std::chrono::milliseconds(static_cast<long long>(flags_.timeout_s * 1000.0)));
    while (!ctx_.StopRequested() && brids::dds::Clock::now() < deadline) {
      Drop();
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
  void Drop() {
    if (!flags_.observe) return;
    (void)episodes_->Take();
    (void)poses_->Take();
    (void)frames_->Take();
    (void)actions_->Take();
  }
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
  std::optional<brids::dds::Reader<brids::wire::EpisodeControl>> episodes_;  // --observe
  std::optional<brids::dds::Reader<brids::wire::Pose>> poses_;
  std::optional<brids::dds::Reader<brids::wire::Frame>> frames_;
  std::optional<brids::dds::Reader<brids::wire::Action>> actions_;
};

}  // namespace

int main(int argc, char** argv) { return brids::dds::RunNode<CollectorNode>(argc, argv); }
