#include "deploy/plots/log_figures.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>

#include "agents/learning/q_table.hpp"
#include "deploy/experiment/study_report.hpp"
#include "deploy/recorder/csv_export.hpp"

namespace brids::plots {
namespace {

using FrameKey = std::pair<std::uint32_t, std::uint32_t>;  // episode, frame

struct Positions {
  std::optional<wire::Pose> insect;
  std::map<std::int32_t, wire::Pose> robots;
};

// The poses of every frame, in frame order; robots missing from a frame keep their last pose.
std::map<FrameKey, Positions> Frames(const record::SessionContents& log) {
  std::map<FrameKey, Positions> frames;
  const auto pose_topic = record::TopicIndex(log, "brids/pose");
  for (const auto& s : log.samples) {
    const auto* p = std::get_if<wire::Pose>(&s.value);
    if (p == nullptr || s.topic != pose_topic) continue;
    Positions& f = frames[{p->episode, p->frame}];
    if (p->kind == wire::EntityKind::kInsect) {
      f.insect = *p;
    } else {
      f.robots[p->entity_id] = *p;
    }
  }
  std::map<std::int32_t, wire::Pose> last;
  for (auto& [key, f] : frames) {
    for (const auto& [id, p] : f.robots) last[id] = p;
    for (const auto& [id, p] : last) f.robots.try_emplace(id, p);
  }
  return frames;
}

deploy::StudyProvenance Provenance(const record::SessionContents& log,
                                   const std::filesystem::path& file, std::uint64_t seed) {
  auto p = deploy::StudyProvenance::Of(log.info.config_file, {seed}, {});
  p.overrides.push_back("log " + file.filename().string());
  return p;
}

}  // namespace

std::vector<std::filesystem::path> PlotLog(const std::filesystem::path& file,
                                           const std::filesystem::path& dir,
                                           const LogFigureOptions& options) {
  const record::SessionContents log = record::ReadSession(
      file, [](const std::string& w) { std::cerr << "warning: " << w << "\n"; });
  config::LoadedConfig cfg;
  cfg.config = record::RecordedConfig(log.info, file);
  cfg.file = log.info.config_file;
  const auto& world = cfg.config.world();
  const std::uint64_t seed = cfg.config.run().seed();
  const std::string arm = "recorded " + cfg.config.sharing().strategy();

  const auto frames = Frames(log);
  if (frames.empty()) throw record::SessionError(file.string() + ": no brids/pose samples to draw");
  std::vector<std::filesystem::path> written;
  std::filesystem::create_directories(dir);

  // trajectory.csv through the study's writer: one traced run of the recorded frames.
  deploy::TracedRun run;
  run.arm = arm;
  run.seed = seed;
  std::int32_t robots = 0;
  for (const auto& [key, f] : frames) {
    if (!f.robots.empty()) robots = std::max(robots, f.robots.rbegin()->first);
  }
  for (const auto& [key, f] : frames) {
    if (!f.insect) continue;
    deploy::TracedRun::Frame fr{
        key.first,
        key.second,
        Vec2(f.insect->x_mm, f.insect->y_mm),
        {},
        std::hypot(f.insect->x_mm - world.goal().x_mm(), f.insect->y_mm - world.goal().y_mm())};
    for (std::int32_t id = 1; id <= robots; ++id) {
      const auto it = f.robots.find(id);
      fr.robots.push_back(it == f.robots.end() ? Vec2(NAN, NAN)
                                               : Vec2(it->second.x_mm, it->second.y_mm));
    }
    run.frames.push_back(std::move(fr));
  }

  // The policy: the last merged table of the agent, with its own table's visit counts.
  std::optional<wire::MergedQTable> merged;
  std::optional<wire::QTable> own;
  for (const auto& s : log.samples) {
    if (const auto* m = std::get_if<wire::MergedQTable>(&s.value);
        m != nullptr && wire::IsMergedTableOf(*m, options.policy_agent) &&
        (!merged || m->episode >= merged->episode)) {
      merged = *m;
    }
    if (const auto* q = std::get_if<wire::QTable>(&s.value); q != nullptr &&
                                                             q->agent_id == options.policy_agent &&
                                                             (!own || q->episode >= own->episode)) {
      own = *q;
    }
  }
  if (merged &&
      merged->values.size() == static_cast<std::size_t>(merged->n_states) * merged->n_actions) {
    agents::QTable table(merged->n_states, merged->n_actions);
    table.SetValues(Eigen::Map<const agents::QTable::Values>(merged->values.data(),
                                                             merged->n_states, merged->n_actions));
    if (own && own->n_states == merged->n_states && own->n_actions == merged->n_actions &&
        own->visits.size() == merged->values.size()) {
      table.SetVisits(Eigen::Map<const agents::QTable::Visits>(own->visits.data(), own->n_states,
                                                               own->n_actions));
    }
    run.final_tables.push_back(std::move(table));
  }

  const auto prov = Provenance(log, file, seed);
  written.push_back(dir / "trajectory.csv");
  deploy::WriteTrajectoryCsv(written.back(), {run}, prov);
  const std::uint32_t episode = options.episode.value_or(frames.rbegin()->first.first);
  const ArenaGeometry arena{world.arena().width_mm(), world.arena().height_mm(),
                            world.goal().x_mm(), world.goal().y_mm(),
                            world.goal().arrival_radius_mm()};
  written.push_back(dir / "trajectory.png");
  PlotTrajectory(dir / "trajectory.csv", episode, written.back(), arena);
  written.push_back(dir / "distance_trace.png");
  PlotDistanceTrace(dir / "trajectory.csv", episode, written.back());
  if (!run.final_tables.empty()) {
    written.push_back(dir / "policy.csv");
    deploy::WritePolicyCsv(written.back(), run, cfg, prov);
    written.push_back(dir / "policy.png");
    PlotPolicy(dir / "policy.csv", written.back());
  } else {
    std::cerr << "warning: " << file.string() << ": no merged table of agent "
              << options.policy_agent << " recorded: no policy figure\n";
  }
  return written;
}

}  // namespace brids::plots
