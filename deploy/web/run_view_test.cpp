#include "deploy/web/run_view.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

namespace brids::web {
namespace {

using nlohmann::json;

config::Config Small() {
  config::Config c;
  c.mutable_world()->mutable_arena()->set_width_mm(2000);
  c.mutable_world()->mutable_arena()->set_height_mm(1000);
  c.mutable_world()->mutable_goal()->set_x_mm(1500);
  c.mutable_world()->mutable_goal()->set_y_mm(800);
  c.mutable_web()->set_trail(3);
  c.mutable_episode()->set_episodes(4);
  return c;
}

wire::Pose PoseOf(int id, double x, double y, double theta) {
  wire::Pose p;
  p.entity_id = id;
  p.kind = id == wire::kInsectEntityId ? wire::EntityKind::kInsect : wire::EntityKind::kRobot;
  p.x_mm = x;
  p.y_mm = y;
  p.theta_rad = theta;
  return p;
}

const json* EntityNamed(const json& scene, const std::string& id) {
  for (const auto& e : scene["entities"]) {
    if (e["id"] == id) return &e;
  }
  return nullptr;
}

TEST(RunView, StateHasRobotsBeetleTrailAgentsAndEpisodes) {
  RunView v(Small());
  EXPECT_TRUE(v.OnPose(PoseOf(2, 100, 200, 0.5)));
  EXPECT_FALSE(v.OnPose(PoseOf(3, std::numeric_limits<double>::quiet_NaN(), 0, 0)));
  for (int k = 0; k < 5; ++k) v.OnPose(PoseOf(wire::kInsectEntityId, 10.0 * k, 20, 0));
  v.OnFrame({.episode = 2, .number = 17});
  v.OnStats({.agent_id = 2, .episode = 1, .avg_reward = 0.25});
  wire::EpisodeRecord r;
  r.episode = 1;
  r.arrived = true;
  r.arrival_frame = 123;
  r.scores = {{.agent_id = 2, .score = 0.9, .weight = 0.6}};
  v.OnRecord(r);
  v.SetEStop({true, "e-stop from source 201: test"});
  const json s = json::parse(v.StateJson(R"({"control":true})"));
  EXPECT_EQ(s["episode"], 2);
  EXPECT_EQ(s["frame"], 17);
  EXPECT_EQ(s["episodes_planned"], 4);
  EXPECT_EQ(s["control"], true);
  EXPECT_EQ(s["estop"]["latched"], true);
  ASSERT_EQ(s["robots"].size(), 1u);  // the NaN pose is refused
  EXPECT_EQ(s["robots"][0]["id"], 2);
  EXPECT_DOUBLE_EQ(s["robots"][0]["y_mm"].get<double>(), 200);
  EXPECT_DOUBLE_EQ(s["beetle"]["x_mm"].get<double>(), 40);
  ASSERT_EQ(s["trail"].size(), 3u);  // web.trail bounds it, oldest dropped
  EXPECT_DOUBLE_EQ(s["trail"][0][0].get<double>(), 20);
  ASSERT_EQ(s["agents"].size(), 1u);
  EXPECT_DOUBLE_EQ(s["agents"][0]["reward"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(s["agents"][0]["weight"].get<double>(), 0.6);
  ASSERT_EQ(s["episodes"].size(), 1u);
  EXPECT_EQ(s["episodes"][0]["arrival_frame"], 123);
}

TEST(RunView, StartOfANewEpisodeClearsTheTrail) {
  RunView v(Small());
  v.OnPose(PoseOf(wire::kInsectEntityId, 1, 2, 0));
  v.OnPose(PoseOf(wire::kInsectEntityId, 3, 4, 0));
  v.OnEpisode({.episode = 1, .phase = wire::EpisodePhase::kStart});
  EXPECT_TRUE(json::parse(v.StateJson())["trail"].empty());
  EXPECT_TRUE(json::parse(v.StateJson())["running"].get<bool>());
}

TEST(RunView, SceneDrawsArenaGoalRobotsWithHeadingsBeetleAndTrailInMetres) {
  RunView v(Small());
  v.OnPose(PoseOf(1, 500, 250, std::numbers::pi / 2));
  v.OnPose(PoseOf(wire::kInsectEntityId, 1000, 500, 0));
  v.OnPose(PoseOf(wire::kInsectEntityId, 1010, 500, 0));
  const json scene = json::parse(v.SceneJson(3'000'000'123));
  for (const char* id : {"arena", "goal", "robot-1", "beetle", "trail"}) {
    ASSERT_NE(EntityNamed(scene, id), nullptr) << id;
    EXPECT_EQ((*EntityNamed(scene, id))["frame_id"], "arena");
  }
  const json& robot = *EntityNamed(scene, "robot-1");
  EXPECT_EQ(robot["timestamp"]["sec"], 3);
  EXPECT_EQ(robot["timestamp"]["nsec"], 123);
  EXPECT_DOUBLE_EQ(robot["cylinders"][0]["pose"]["position"]["x"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(robot["cylinders"][0]["pose"]["position"]["y"].get<double>(), 0.25);
  // Heading +90 degrees: a quaternion about z of angle pi/2.
  const json& q = robot["arrows"][0]["pose"]["orientation"];
  EXPECT_NEAR(q["z"].get<double>(), std::sin(std::numbers::pi / 4), 1e-12);
  EXPECT_NEAR(q["w"].get<double>(), std::cos(std::numbers::pi / 4), 1e-12);
  EXPECT_EQ(robot["texts"][0]["text"], "1");
  const json& trail = *EntityNamed(scene, "trail");
  ASSERT_EQ(trail["lines"][0]["points"].size(), 2u);
  EXPECT_DOUBLE_EQ(trail["lines"][0]["points"][1]["x"].get<double>(), 1.01);
  const json& goal = *EntityNamed(scene, "goal");
  EXPECT_DOUBLE_EQ(goal["spheres"][0]["pose"]["position"]["x"].get<double>(), 1.5);
  EXPECT_EQ(json::parse(std::string(RunView::SceneSchema()))["title"], "foxglove.SceneUpdate");
}

}  // namespace
}  // namespace brids::web
