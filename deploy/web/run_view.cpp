#include "deploy/web/run_view.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

namespace brids::web {

namespace {

using nlohmann::json;

constexpr double kMm = 0.001;  // the scene is in metres

json Vec(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }

// A pose in the arena plane at height z, turned by 'theta' about +z.
json PoseAt(double x_mm, double y_mm, double z_m, double theta = 0) {
  return {{"position", Vec(x_mm * kMm, y_mm * kMm, z_m)},
          {"orientation",
           {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(theta / 2)}, {"w", std::cos(theta / 2)}}}};
}

json Colour(double r, double g, double b, double a = 1) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

// Robot 'id' gets a hue of its own (golden-angle steps), full saturation.
json RobotColour(int id) {
  const double h = std::fmod(id * 0.381966, 1.0) * 6;
  const double f = h - std::floor(h);
  const double v[6][3] = {{1, f, 0},     {1 - f, 1, 0}, {0, 1, f},
                          {0, 1 - f, 1}, {f, 0, 1},     {1, 0, 1 - f}};
  const auto& c = v[static_cast<int>(h) % 6];
  return Colour(0.15 + 0.75 * c[0], 0.15 + 0.75 * c[1], 0.15 + 0.75 * c[2]);
}

json Entity(const std::string& id, std::int64_t stamp_ns) {
  return {{"timestamp", {{"sec", stamp_ns / 1000000000}, {"nsec", stamp_ns % 1000000000}}},
          {"frame_id", "arena"},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},
          {"frame_locked", false},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", json::array()},
          {"spheres", json::array()},
          {"cylinders", json::array()},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}

json Line(int type, const json& points, double thickness, const json& colour) {
  return {{"type", type},
          {"pose", PoseAt(0, 0, 0)},
          {"thickness", thickness},
          {"scale_invariant", false},
          {"points", points},
          {"color", colour},
          {"colors", json::array()},
          {"indices", json::array()}};
}

json Circle(double x_mm, double y_mm, double r_mm, double z) {
  json points = json::array();
  for (int k = 0; k < 48; ++k) {
    const double a = 2 * std::numbers::pi * k / 48;
    points.push_back(Vec((x_mm + r_mm * std::cos(a)) * kMm, (y_mm + r_mm * std::sin(a)) * kMm, z));
  }
  return points;
}

json Arrow(double x_mm, double y_mm, double theta, double length_mm, const json& colour) {
  return {{"pose", PoseAt(x_mm, y_mm, 0.03, theta)},  {"shaft_length", length_mm * 0.65 * kMm},
          {"shaft_diameter", length_mm * 0.12 * kMm}, {"head_length", length_mm * 0.35 * kMm},
          {"head_diameter", length_mm * 0.3 * kMm},   {"color", colour}};
}

json Text(double x_mm, double y_mm, const std::string& text) {
  return {{"pose", PoseAt(x_mm, y_mm, 0.08)}, {"billboard", true},        {"font_size", 14.0},
          {"scale_invariant", true},          {"color", Colour(1, 1, 1)}, {"text", text}};
}

json OrNull(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

}  // namespace

RunView::RunView(const config::Config& config)
    : config_(config), trail_max_(config.web().trail()) {}

bool RunView::OnPose(const wire::Pose& p) {
  if (!std::isfinite(p.x_mm) || !std::isfinite(p.y_mm) || !std::isfinite(p.theta_rad)) return false;
  const Body b{p.x_mm, p.y_mm, p.theta_rad};
  if (p.kind == wire::EntityKind::kInsect) {
    beetle_ = b;
    if (trail_max_ > 0) {
      trail_.emplace_back(p.x_mm, p.y_mm);
      while (trail_.size() > trail_max_) trail_.pop_front();
    }
  } else {
    robots_[p.entity_id] = b;
  }
  return true;
}

void RunView::OnFrame(const wire::Frame& f) {
  episode_ = f.episode;
  frame_ = f.number;
  running_ = !f.terminated && !f.truncated;
  arrival_frame_ = f.arrival_frame;
  mean_distance_mm_ = f.mean_insect_goal_distance_mm;
}

void RunView::OnEpisode(const wire::EpisodeControl& c) {
  if (c.phase != wire::EpisodePhase::kStart) {
    running_ = false;
    return;
  }
  if (c.episode != episode_) trail_.clear();
  episode_ = c.episode;
  frame_ = 0;
  running_ = true;
}

void RunView::OnStats(const wire::EpisodeStats& s) {
  Agent& a = agents_[s.agent_id];
  a.reward = s.avg_reward;
  a.stats_episode = s.episode;
}

void RunView::OnRecord(const wire::EpisodeRecord& r) {
  records_[r.episode] = r;
  for (const auto& sc : r.scores) {
    agents_[sc.agent_id].score = sc.score;
    agents_[sc.agent_id].weight = sc.weight;
  }
}

std::string RunView::StateJson(std::string_view extra_json_object) const {
  const auto& world = config_.world();
  json j;
  j["arena"] = {{"width_mm", world.arena().width_mm()}, {"height_mm", world.arena().height_mm()}};
  j["goal"] = {{"x_mm", world.goal().x_mm()},
               {"y_mm", world.goal().y_mm()},
               {"arrival_radius_mm", world.goal().arrival_radius_mm()}};
  j["robot_radius_mm"] = world.robot().body_radius_mm();
  j["beetle_radius_mm"] = world.insect().body_radius_mm();
  j["mode"] = config::Runtime::Mode_Name(config_.runtime().mode());
  j["episodes_planned"] = config_.episode().episodes();
  j["iterations"] = config_.episode().iterations();
  j["episode"] = episode_;
  j["frame"] = frame_;
  j["running"] = running_;
  j["arrival_frame"] = arrival_frame_;
  j["mean_distance_mm"] = mean_distance_mm_;
  j["estop"] = {{"latched", estop_.latched}, {"reason", estop_.reason}};
  j["robots"] = json::array();
  for (const auto& [id, b] : robots_) {
    j["robots"].push_back({{"id", id}, {"x_mm", b.x}, {"y_mm", b.y}, {"theta_rad", b.theta}});
  }
  j["beetle"] =
      beetle_ ? json{{"x_mm", beetle_->x}, {"y_mm", beetle_->y}, {"theta_rad", beetle_->theta}}
              : json(nullptr);
  j["trail"] = json::array();
  for (const auto& [x, y] : trail_) j["trail"].push_back({x, y});
  j["agents"] = json::array();
  for (const auto& [id, a] : agents_) {
    j["agents"].push_back({{"id", id},
                           {"reward", OrNull(a.reward)},
                           {"reward_episode", a.stats_episode},
                           {"score", OrNull(a.score)},
                           {"weight", OrNull(a.weight)}});
  }
  j["episodes"] = json::array();
  for (const auto& [n, r] : records_) {
    json scores = json::array();
    for (const auto& sc : r.scores) {
      scores.push_back({{"id", sc.agent_id}, {"score", sc.score}, {"weight", sc.weight}});
    }
    j["episodes"].push_back({{"episode", n},
                             {"arrived", r.arrived},
                             {"arrival_frame", r.arrival_frame},
                             {"iterations", r.iterations},
                             {"mean_distance_mm", r.mean_insect_goal_distance_mm},
                             {"strategy", r.strategy},
                             {"scores", scores}});
  }
  j.update(json::parse(extra_json_object));
  return j.dump();
}

std::string RunView::SceneJson(std::int64_t stamp_ns) const {
  const auto& world = config_.world();
  const double w = world.arena().width_mm();
  const double h = world.arena().height_mm();
  json entities = json::array();

  json arena = Entity("arena", stamp_ns);
  arena["cubes"].push_back({{"pose", PoseAt(w / 2, h / 2, -0.006)},
                            {"size", Vec(w * kMm, h * kMm, 0.01)},
                            {"color", Colour(0.16, 0.17, 0.19)}});
  arena["lines"].push_back(Line(
      1,
      json::array({Vec(0, 0, 0), Vec(w * kMm, 0, 0), Vec(w * kMm, h * kMm, 0), Vec(0, h * kMm, 0)}),
      0.01, Colour(0.8, 0.8, 0.8)));
  entities.push_back(arena);

  json goal = Entity("goal", stamp_ns);
  const double gx = world.goal().x_mm(), gy = world.goal().y_mm();
  goal["lines"].push_back(Line(1, Circle(gx, gy, world.goal().arrival_radius_mm(), 0.002), 0.006,
                               Colour(0.2, 0.9, 0.3)));
  goal["spheres"].push_back({{"pose", PoseAt(gx, gy, 0.0)},
                             {"size", Vec(0.012, 0.012, 0.012)},
                             {"color", Colour(0.2, 0.9, 0.3)}});
  goal["texts"].push_back(Text(gx, gy, "goal"));
  entities.push_back(goal);

  const double rr = std::max(world.robot().body_radius_mm(), 5.0);
  for (const auto& [id, b] : robots_) {
    json e = Entity("robot-" + std::to_string(id), stamp_ns);
    e["cylinders"].push_back({{"pose", PoseAt(b.x, b.y, 0.02)},
                              {"size", Vec(2 * rr * kMm, 2 * rr * kMm, 0.04)},
                              {"bottom_scale", 1.0},
                              {"top_scale", 1.0},
                              {"color", RobotColour(id)}});
    e["arrows"].push_back(Arrow(b.x, b.y, b.theta, 2.2 * rr, Colour(1, 1, 1)));
    e["texts"].push_back(Text(b.x, b.y, std::to_string(id)));
    entities.push_back(e);
  }
  if (beetle_) {
    const double br = std::max(world.insect().body_radius_mm(), 5.0);
    json e = Entity("beetle", stamp_ns);
    e["spheres"].push_back({{"pose", PoseAt(beetle_->x, beetle_->y, 0.015, beetle_->theta)},
                            {"size", Vec(2.2 * br * kMm, 1.4 * br * kMm, 0.03)},
                            {"color", Colour(0.55, 0.33, 0.12)}});
    e["arrows"].push_back(
        Arrow(beetle_->x, beetle_->y, beetle_->theta, 2.5 * br, Colour(1, 0.8, 0.3)));
    e["texts"].push_back(Text(beetle_->x, beetle_->y, "beetle"));
    entities.push_back(e);
  }
  json trail = Entity("trail", stamp_ns);
  if (trail_.size() >= 2) {
    json points = json::array();
    for (const auto& [x, y] : trail_) points.push_back(Vec(x * kMm, y * kMm, 0.001));
    trail["lines"].push_back(Line(0, points, 0.004, Colour(1, 0.8, 0.3, 0.8)));
  }
  entities.push_back(trail);
  return json{{"deletions", json::array()}, {"entities", entities}}.dump();
}

std::string_view RunView::SceneSchema() {
  // foxglove.SceneUpdate as JSON schema: the members this node fills (the full schema is
  // Foxglove's; panels look at schemaName).
  return R"({"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object"}},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"arrows":{"type":"array"},"cubes":{"type":"array"},"spheres":{"type":"array"},"cylinders":{"type":"array"},"lines":{"type":"array"},"triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}}}}})";
}

}  // namespace brids::web
