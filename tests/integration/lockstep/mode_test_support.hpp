// Helpers of the real-time, free-run and evaluation scenarios (real processes on loopback,
// observed from the test process as a DDS participant): the shipped configs and an observer
// on the run's domain with the Cyclone XML the nodes generate.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/entities.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {

inline const std::filesystem::path kModeConfigs =
    std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "config";

// This process on the run's domain.
struct ModeObserver {
  ModeObserver(const std::filesystem::path& config, const std::vector<std::string>& overrides)
      : cfg(config::LoadConfig(config, overrides)),
        domain(cfg.config.runtime().domain_id(), dds::CycloneXml(cfg.config.runtime().network())),
        participant(domain, "mode-test") {}
  config::LoadedConfig cfg;
  dds::Domain domain;
  dds::Participant participant;
};

// bridge.robot of 'config' with every device moved into 'dir' (dir/epuck<id>; the emulators
// and the bridge read the same entries), as one --set override: parallel runs of a shipped
// emulated config do not share pty symlinks.
inline std::string RobotsIn(const std::filesystem::path& config, const std::filesystem::path& dir) {
  const config::Config shipped = config::LoadConfig(config).config;
  std::string items;
  for (const config::RobotLink& r : shipped.bridge().robot()) {
    items += (items.empty() ? "" : ",") + std::string("{robot_id: ") +
             std::to_string(r.robot_id()) + " device: \"" +
             (dir / ("epuck" + std::to_string(r.robot_id()))).string() +
             "\" protocol: " + config::RobotLink::Protocol_Name(r.protocol()) + "}";
  }
  return "bridge.robot=" + items;
}

// The overrides of one auto-started real-time episode of 'iterations' frames (no wall-clock
// timeout) on 'domain' of an emulated config, its files in 'dir' (run.out_dir = dir/out, the
// robots' ptys as RobotsIn), then 'extra'.
inline std::vector<std::string> OneEmulatedEpisode(const std::filesystem::path& config, int domain,
                                                   std::uint32_t iterations,
                                                   const std::filesystem::path& dir,
                                                   const std::vector<std::string>& extra = {}) {
  std::vector<std::string> o{"runtime.domain_id=" + std::to_string(domain),
                             "episode.episodes=1",
                             "episode.iterations=" + std::to_string(iterations),
                             "runtime.auto_start=true",
                             "runtime.episode_timeout_s=0",
                             "run.out_dir=\"" + (dir / "out").string() + "\"",
                             RobotsIn(config, dir)};
  o.insert(o.end(), extra.begin(), extra.end());
  return o;
}

// Reader options keeping 'depth' samples per instance: nothing a run publishes is replaced
// before the test takes it.
inline dds::QosOptions DeepHistory(std::int32_t depth = 100000) {
  dds::QosOptions o;
  o.history_depth = depth;
  return o;
}

// Polls 'bus' (anything with Poll()) until 'done' holds; false after 'timeout'.
template <typename B>
bool PollUntil(B& bus, const std::function<bool()>& done, std::chrono::seconds timeout) {
  return dds::internal::PollUntil(
      [&] {
        bus.Poll();
        return done();
      },
      dds::In(timeout), std::chrono::milliseconds(2));
}

// The latest pose of every entity, with every frame's poses kept by (episode, frame).
struct PoseLog {
  explicit PoseLog(const dds::Participant& p) : reader(p, dds::kPoseTopic) {}
  void Poll() {
    for (auto& s : reader.Take()) {
      if (!s.info.valid) continue;
      latest[s.data.entity_id] = s.data;
      history[s.data.entity_id].push_back(s.data);
    }
  }
  dds::Reader<wire::Pose> reader;
  std::map<std::int32_t, wire::Pose> latest;
  std::map<std::int32_t, std::vector<wire::Pose>> history;
};

}  // namespace brids::lockstep
