#include "deploy/runner/episode_runner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "idl/core/random_stream.hpp"

namespace brids::deploy {
namespace {

config::LoadedConfig Shipped(const std::vector<std::string>& overrides = {}) {
  return config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt",
                            overrides, config::Deployment::kInProcess);
}

TEST(InProcessRun, SameSeedGivesIdenticalRuns) {
  const auto cfg = Shipped({"episode.episodes=2", "episode.iterations=200"});
  InProcessRun a(cfg);
  InProcessRun b(cfg);
  std::vector<Vec2> traj_a;
  std::vector<Vec2> traj_b;
  const RunResult ra =
      a.Run([&](const FrameSample& f) { traj_a.push_back(f.world.insect.position); });
  const RunResult rb =
      b.Run([&](const FrameSample& f) { traj_b.push_back(f.world.insect.position); });
  ASSERT_EQ(traj_a.size(), 400u);
  EXPECT_EQ(traj_a, traj_b);
  ASSERT_EQ(ra.episodes.size(), 2u);
  for (std::size_t e = 0; e < 2; ++e) {
    EXPECT_EQ(ra.episodes[e].mean_goal_distance_mm, rb.episodes[e].mean_goal_distance_mm);
    EXPECT_EQ(ra.episodes[e].arrival_iteration, rb.episodes[e].arrival_iteration);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(ra.episodes[e].agents[i].score, rb.episodes[e].agents[i].score);
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ra.final_tables[i].values(), rb.final_tables[i].values());
  }
}

TEST(InProcessRun, DifferentSeedsGiveDifferentRuns) {
  InProcessRun a(Shipped({"episode.episodes=1", "episode.iterations=100", "run.seed=1"}));
  InProcessRun b(Shipped({"episode.episodes=1", "episode.iterations=100", "run.seed=2"}));
  EXPECT_NE(a.Run().episodes[0].mean_goal_distance_mm, b.Run().episodes[0].mean_goal_distance_mm);
}

TEST(InProcessRun, SharedStrategiesLeaveEveryLearnerWithTheSameTable) {
  for (const char* s : {"equal", "score_weighted", "visit_weighted"}) {
    InProcessRun run(Shipped(
        {"episode.episodes=1", "episode.iterations=150", std::string("sharing.strategy=") + s}));
    const RunResult r = run.Run();
    EXPECT_TRUE(r.episodes[0].shared);
    EXPECT_EQ(r.final_tables[0].values(), r.final_tables[1].values()) << s;
    EXPECT_EQ(r.final_tables[1].values(), r.final_tables[2].values()) << s;
    double weights = 0.0;
    for (const auto& a : r.episodes[0].agents) weights += a.weight;
    EXPECT_NEAR(weights, 1.0, 1e-9) << s;
  }
}

TEST(InProcessRun, NoSharingKeepsTablesApart) {
  InProcessRun run(
      Shipped({"episode.episodes=1", "episode.iterations=150", "sharing.strategy=none"}));
  const RunResult r = run.Run();
  EXPECT_NE(r.final_tables[0].values(), r.final_tables[1].values());
}

TEST(InProcessRun, EndOnArrivalStopsTheEpisodeAndRecordsTheIteration) {
  // A huge arrival radius: the insect starts inside it and arrives at iteration 1.
  InProcessRun run(Shipped(
      {"episode.episodes=1", "world.goal.arrival_radius_mm=5000", "episode.end_on_arrival=true"}));
  const RunResult r = run.Run();
  ASSERT_TRUE(r.episodes[0].arrival_iteration.has_value());
  EXPECT_EQ(*r.episodes[0].arrival_iteration, 1u);
  EXPECT_EQ(r.episodes[0].iterations, 1u);
}

TEST(InProcessRun, ScoresAreFiniteAndInRange) {
  InProcessRun run(Shipped({"episode.episodes=2", "episode.iterations=200"}));
  for (const auto& e : run.Run().episodes) {
    for (const auto& a : e.agents) {
      EXPECT_GE(a.score, 0.0);
      EXPECT_LE(a.score, 1.0);
      EXPECT_GE(a.weight, 0.0);
      EXPECT_LE(a.weight, 1.0);
    }
  }
}

// Issue 20: greedy evaluation episodes after every training episode.
TEST(GreedyEvaluation, LeavesTheTrainingBitForBitAndRunsOnEachEpisodesSeed) {
  const std::vector<std::string> base = {"episode.episodes=3", "episode.iterations=200"};
  auto with = base;
  with.push_back("learning.evaluation.greedy_after_episode=true");
  const RunResult plain = InProcessRun(Shipped(base)).Run();
  const RunResult evaluated = InProcessRun(Shipped(with)).Run();
  EXPECT_TRUE(plain.evaluations.empty());
  ASSERT_EQ(evaluated.evaluations.size(), 3u);
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(plain.episodes[e].mean_goal_distance_mm, evaluated.episodes[e].mean_goal_distance_mm);
    EXPECT_EQ(plain.episodes[e].arrival_iteration, evaluated.episodes[e].arrival_iteration);
    const auto& g = evaluated.evaluations[e];
    EXPECT_EQ(g.episode, e + 1);
    EXPECT_EQ(g.seed, evaluated.episodes[e].seed);
    EXPECT_EQ(g.strategy, "greedy");
    EXPECT_TRUE(g.agents.empty());
    EXPECT_EQ(g.iterations, 200u);
    EXPECT_NE(g.mean_goal_distance_mm, evaluated.episodes[e].mean_goal_distance_mm);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(plain.final_tables[i].values(), evaluated.final_tables[i].values());
    EXPECT_EQ(plain.final_tables[i].visit_counts(), evaluated.final_tables[i].visit_counts());
  }
}

TEST(GreedyEvaluation, TheLastEvaluationIsTheFinalTablesPlayedOnTheLastSeed) {
  // What brids_inprocess --evaluate does with the policy files a distributed run leaves.
  const auto cfg = Shipped({"episode.episodes=2", "episode.iterations=150",
                            "learning.evaluation.greedy_after_episode=true"});
  const RunResult r = InProcessRun(cfg).Run();
  GreedyEvaluator eval(cfg);
  std::vector<const agents::QTable*> tables;
  for (const auto& t : r.final_tables) tables.push_back(&t);
  const auto again = eval.Evaluate(tables, 2, EpisodeSeed(cfg.config.run().seed(), 2));
  EXPECT_EQ(again.mean_goal_distance_mm, r.evaluations[1].mean_goal_distance_mm);
  EXPECT_EQ(again.arrival_iteration, r.evaluations[1].arrival_iteration);
}

TEST(GreedyEvaluation, PlaysTheTablesGreedyActionWithoutExploring) {
  // Every table's only maximum is action 3 (goal direction + 135 deg): whatever epsilon says,
  // every robot steps step_mm that way every frame. Replayed here with the simulator alone.
  const auto cfg = Shipped({"episode.iterations=60", "learning.q.epsilon=1"});
  GreedyEvaluator eval(cfg);
  const std::uint32_t states = agents::StateSpace(cfg.config.learning().state()).size();
  agents::QTable t(states, 8, 0.0);
  agents::QTable::Values v = t.values();
  v.col(3).setConstant(1.0);
  t.SetValues(v);
  const std::vector<const agents::QTable*> tables(3, &t);
  std::vector<Vec2> seen;
  const auto rec = eval.Evaluate(
      tables, 1, 77, [&](const FrameSample& f) { seen.push_back(f.world.insect.position); });
  sim::Simulator sim(cfg.config.world(), 3);
  sim.Reset(77);
  const Vec2 goal(cfg.config.world().goal().x_mm(), cfg.config.world().goal().y_mm());
  const double step = cfg.config.learning().actions().step_mm();
  std::vector<Vec2> expected;
  double sum = 0.0;
  for (int k = 0; k < 60; ++k) {
    const Vec2 to_goal = goal - sim.state().insect.position;
    const double dir = std::atan2(to_goal.y(), to_goal.x()) + 3 * (2.0 * std::numbers::pi / 8.0);
    std::vector<sim::RobotCommand> c;
    for (const auto& robot : sim.state().robots) {
      c.push_back({robot.position + step * Vec2(std::cos(dir), std::sin(dir)), false, false});
    }
    sim.Step(c);
    expected.push_back(sim.state().insect.position);
    sum += sim.InsectGoalDistance();
  }
  ASSERT_EQ(seen.size(), expected.size());
  for (std::size_t k = 0; k < seen.size(); ++k) {
    EXPECT_NEAR((seen[k] - expected[k]).norm(), 0.0, 1e-9) << "frame " << k + 1;
  }
  EXPECT_NEAR(rec.mean_goal_distance_mm, sum / 60, 1e-9);
}

TEST(ShareWithinEpisode, MergesEveryKIterationsOnlyWhenAsked) {
  const std::vector<std::string> base{"episode.episodes=1", "episode.iterations=120"};
  auto with = [&](const std::string& every) {
    auto o = base;
    o.push_back("sharing.every_iterations=" + every);
    return Shipped(o);
  };
  const RunResult once = InProcessRun(Shipped(base)).Run();
  // K = the episode's length never comes within the episode: the same run.
  const RunResult never = InProcessRun(with("120")).Run();
  EXPECT_EQ(once.final_tables[0].values(), never.final_tables[0].values());
  EXPECT_EQ(once.episodes[0].mean_goal_distance_mm, never.episodes[0].mean_goal_distance_mm);
  // K = 40: merges after iterations 40 and 80 change the trajectory; the end-of-episode score
  // is on the last window's rewards: a step's reward is scored when the next frame is acted on,
  // so the share after step 80 has seen 79 and the last window holds 120 - 79 = 41.
  const RunResult often = InProcessRun(with("40")).Run();
  EXPECT_NE(once.episodes[0].mean_goal_distance_mm, often.episodes[0].mean_goal_distance_mm);
  for (const auto& a : often.episodes[0].agents) EXPECT_EQ(a.stats.iterations, 41u);
  for (const auto& a : once.episodes[0].agents) EXPECT_EQ(a.stats.iterations, 120u);
}

// The runner against the protocol played by hand with the libraries: two episodes of 100
// iterations, score-weighted sharing every 40: merges after iterations 40 and 80 (before frame
// 41 and 81 are acted on), each on the window since the last merge, then after the episode;
// 2 replay sweeps at the episode's end, and with replay_before_each_share before every merge.
// 'extra' overrides: e.g. the replay memory and the replay after the merge (at BeginEpisode,
// so on the table adopted from the merge after the previous episode).
void ExpectTheProtocolPlayedByHand(bool replay_first, const std::vector<std::string>& extra = {}) {
  SCOPED_TRACE(replay_first ? "replay before each share" : "replay at the end only");
  std::vector<std::string> overrides{"episode.episodes=2", "episode.iterations=100",
                                     "sharing.strategy=score_weighted",
                                     "sharing.every_iterations=40", "learning.q.replay_sweeps=2",
                                     std::string("learning.q.replay_before_each_share=") +
                                         (replay_first ? "true" : "false")};
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  const auto cfg = Shipped(overrides);
  const RunResult run = InProcessRun(cfg).Run();

  const std::uint32_t n = cfg.config.episode().agents();
  sim::Simulator sim(cfg.config.world(), n);
  const coordinator::EpisodeCoordinator coord(cfg);
  std::vector<std::unique_ptr<agents::Learner>> learners;
  for (std::uint32_t id = 1; id <= n; ++id) {
    learners.push_back(std::make_unique<agents::Learner>(cfg, id));
  }
  const Vec2 goal(cfg.config.world().goal().x_mm(), cfg.config.world().goal().y_mm());
  std::vector<agents::EpisodeStats> at_merge(n);
  std::vector<std::vector<double>> scores;  // every merge's scores
  auto merge = [&](std::uint32_t e) {
    std::vector<coordinator::Contribution> in;
    for (std::uint32_t i = 0; i < n; ++i) {
      const agents::EpisodeStats now = learners[i]->stats();
      in.push_back({i + 1, &learners[i]->table(), coordinator::StatsSince(now, at_merge[i]), 0});
      at_merge[i] = now;
    }
    const auto out = coord.FinishEpisode(e, in);
    scores.emplace_back();
    for (const auto& a : out.agents) scores.back().push_back(a.score);
    for (std::uint32_t i = 0; i < n; ++i) learners[i]->mutable_table().SetValues(out.merged[i].values);
    return out;
  };
  std::vector<std::vector<std::uint32_t>> last_window(2);
  for (std::uint32_t e = 1; e <= 2; ++e) {
    const std::uint64_t seed = coord.EpisodeSeed(e);
    sim.Reset(seed);
    for (auto& l : learners) l->BeginEpisode(e, seed);
    std::fill(at_merge.begin(), at_merge.end(), agents::EpisodeStats{});
    std::vector<sim::RobotCommand> commands(n);
    for (std::uint32_t k = 1; k <= 100; ++k) {
      for (std::uint32_t i = 0; i < n; ++i) {
        const agents::Decision d = learners[i]->Act(InProcessRun::ObservationOf(sim.state(), i, goal));
        commands[i] = {d.target, d.hold, false};
      }
      sim.Step(commands);
      if (k == 40 || k == 80) {
        if (replay_first) {
          for (auto& l : learners) l->ReplayEpisodeSoFar();
        }
        (void)merge(e);
      }
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      learners[i]->EndEpisode(InProcessRun::ObservationOf(sim.state(), i, goal), false);
    }
    for (const auto& a : merge(e).agents) last_window[e - 1].push_back(a.stats.iterations);
  }
  ASSERT_EQ(scores.size(), 6u);  // 3 merges an episode
  for (std::uint32_t i = 0; i < n; ++i) {
    EXPECT_EQ(run.final_tables[i].values(), learners[i]->table().values()) << "agent " << i + 1;
    for (std::uint32_t e = 0; e < 2; ++e) {
      EXPECT_EQ(run.episodes[e].agents[i].score, scores[3 * e + 2][i]);
      EXPECT_EQ(run.episodes[e].agents[i].stats.iterations, last_window[e][i]);
      EXPECT_EQ(last_window[e][i], 21u);  // rewards 80..100: scored on frames 81..100 and at the end
    }
  }
  // The windows differ: the six merges' scores are not all one.
  EXPECT_GT(std::set<std::vector<double>>(scores.begin(), scores.end()).size(), 1u);
}

TEST(ShareWithinEpisode, EqualsTheProtocolPlayedByHandWithTheLibraries) {
  ExpectTheProtocolPlayedByHand(false);
  ExpectTheProtocolPlayedByHand(true);
  ExpectTheProtocolPlayedByHand(true, {"learning.q.replay_memory_episodes=1",
                                       "learning.q.replay_sweeps_after_merge=1"});
}

TEST(InProcessRun, ReplayMemoryAndReplayAfterTheMergeChangeTheRun) {
  auto run = [](const std::vector<std::string>& extra) {
    std::vector<std::string> o{"episode.episodes=3", "episode.iterations=100",
                               "learning.q.replay_sweeps=2"};
    o.insert(o.end(), extra.begin(), extra.end());
    return InProcessRun(Shipped(o)).Run();
  };
  const RunResult plain = run({});
  const RunResult memory = run({"learning.q.replay_memory_episodes=2"});
  const RunResult after = run({"learning.q.replay_sweeps_after_merge=1"});
  // Episode 1 is the same (nothing to remember yet, nothing merged before it); later ones not.
  EXPECT_EQ(plain.episodes[0].mean_goal_distance_mm, after.episodes[0].mean_goal_distance_mm);
  EXPECT_NE(plain.final_tables[0].values(), memory.final_tables[0].values());
  EXPECT_NE(plain.final_tables[0].values(), after.final_tables[0].values());
  EXPECT_NE(plain.episodes[2].mean_goal_distance_mm, after.episodes[2].mean_goal_distance_mm);
}

TEST(ShareWithinEpisode, ReplayBeforeEachShareChangesTheRun) {
  auto run = [](const char* replay_first) {
    return InProcessRun(Shipped({"episode.episodes=2", "episode.iterations=100",
                                 "sharing.every_iterations=40", "learning.q.replay_sweeps=2",
                                 std::string("learning.q.replay_before_each_share=") +
                                     replay_first}))
        .Run();
  };
  EXPECT_NE(run("false").final_tables[0].values(), run("true").final_tables[0].values());
}

}  // namespace
}  // namespace brids::deploy
