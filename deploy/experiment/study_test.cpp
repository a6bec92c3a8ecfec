#include "deploy/experiment/study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "deploy/experiment/study_report.hpp"
#include "deploy/experiment/tune.hpp"
#include "deploy/plots/plots.hpp"
#include "idl/core/random_stream.hpp"

namespace brids::deploy {
namespace {

const std::string kConfig = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/study_thesis.pbtxt";

Arm ArmNamed(const std::string& name) {
  for (const auto& a : DefaultArms()) {
    if (a.name == name) return a;
  }
  ADD_FAILURE() << "no arm " << name;
  return {};
}

ArmRuns KnownArm(const std::string& name, const std::vector<std::optional<std::uint32_t>>& arrival,
                 const std::vector<double>& distance) {
  ArmRuns a;
  a.arm.name = name;
  for (std::size_t i = 0; i < arrival.size(); ++i) {
    EpisodeOutcome o;
    o.arrival = arrival[i];
    o.mean_goal_distance_mm = distance[i];
    a.runs.push_back({o});
  }
  return a;
}

TEST(Summarize, KnownSampleCountsNonArrivalsAsCap) {
  const ArmRuns a = KnownArm("a", {100, std::nullopt, 200}, {10.0, 20.0, 60.0});
  const auto s = Summarize(a, 500);
  ASSERT_EQ(s.size(), 1u);
  // arrivals {100, 500, 200}: mean 266.67, sd sqrt(43333.3), t(0.975, 2) = 4.302653.
  EXPECT_NEAR(s[0].arrival.mean, 800.0 / 3.0, 1e-9);
  EXPECT_NEAR(s[0].arrival.sd, std::sqrt(130000.0 / 3.0), 1e-9);
  EXPECT_NEAR(s[0].arrival.half_width, 4.302653 * std::sqrt(130000.0 / 3.0) / std::sqrt(3.0), 1e-4);
  EXPECT_NEAR(s[0].success_rate, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(s[0].distance.mean, 30.0, 1e-12);
  EXPECT_EQ(s[0].arrival.n, 3u);
}

TEST(Compare, ConstantShiftHasZeroWidthAndOneSidedRanks) {
  const ArmRuns a = KnownArm("a", {110, 220, 330, 440, 150, 260}, {1, 2, 3, 4, 5, 6});
  const ArmRuns b = KnownArm("b", {100, 210, 320, 430, 140, 250}, {2, 3, 4, 5, 6, 7});
  const auto c = Compare(a, b, 1, 500);
  EXPECT_NEAR(c.arrival_diff.mean, 10.0, 1e-12);
  EXPECT_NEAR(c.arrival_diff.half_width, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.arrival_test.w_minus, 0.0);
  EXPECT_DOUBLE_EQ(c.arrival_test.w_plus, 21.0);  // ranks 1..6
  EXPECT_NEAR(c.distance_diff.mean, -1.0, 1e-12);
  EXPECT_LT(c.arrival_test.p_two_sided, 0.05);
  EXPECT_THROW(Compare(a, b, 2, 500), std::invalid_argument);
  EXPECT_THROW(Compare(a, KnownArm("c", {1}, {1}), 1, 500), std::invalid_argument);
}

TEST(SeedListText, Ranges) {
  EXPECT_EQ(SeedListText({1, 2, 3, 7, 9, 10}), "1-3,7,9-10");
  EXPECT_EQ(SeedListText({5}), "5");
  EXPECT_EQ(SeedListText(SeedRange(1, 100)), "1-100");
}

TEST(StraightLineBound, RoundsUpAndHandlesInside) {
  config::World w;
  w.mutable_insect()->set_speed_mm(6.0);
  w.mutable_goal()->set_arrival_radius_mm(20.0);
  EXPECT_EQ(StraightLineBound(1100.0, w), 180u);  // 1080 / 6
  EXPECT_EQ(StraightLineBound(1101.0, w), 181u);
  EXPECT_EQ(StraightLineBound(10.0, w), 0u);
}

bool SameOutcomes(const StudyResult& x, const StudyResult& y) {
  if (x.arms.size() != y.arms.size()) return false;
  for (std::size_t a = 0; a < x.arms.size(); ++a) {
    const auto& p = x.arms[a];
    const auto& q = y.arms[a];
    if (p.arm.name != q.arm.name || p.runs.size() != q.runs.size()) return false;
    for (std::size_t s = 0; s < p.runs.size(); ++s) {
      for (std::size_t e = 0; e < p.runs[s].size(); ++e) {
        if (p.runs[s][e].arrival != q.runs[s][e].arrival ||
            p.runs[s][e].mean_goal_distance_mm != q.runs[s][e].mean_goal_distance_mm) {
          return false;
        }
      }
    }
    if (p.mean_distance != q.mean_distance) return false;
  }
  return true;
}

TEST(RunStudy, DeterministicForASeedListAndIndependentOfJobs) {
  const auto cfg = config::LoadConfig(kConfig, {"episode.iterations=100"});
  const std::vector<Arm> arms = {ArmNamed("none/fuzzy"), ArmNamed("score_weighted/fuzzy")};
  StudyOptions o;
  o.seeds = {3, 4, 5};
  o.jobs = 1;
  const StudyResult one = RunStudy(cfg, arms, o);
  const StudyResult again = RunStudy(cfg, arms, o);
  o.jobs = 2;
  const StudyResult two = RunStudy(cfg, arms, o);
  ASSERT_EQ(one.arms.size(), 5u);  // 2 learned + random, herder, bound
  EXPECT_EQ(one.arms[0].runs.size(), 3u);
  EXPECT_EQ(one.arms[0].runs[0].size(), cfg.config.episode().episodes());
  EXPECT_EQ(one.arms[0].mean_distance[0].size(), 100u);
  EXPECT_TRUE(SameOutcomes(one, again));
  EXPECT_TRUE(SameOutcomes(one, two));
  // Not trivially constant: different seeds give different trajectories.
  EXPECT_NE(one.arms[0].runs[0][0].mean_goal_distance_mm,
            one.arms[0].runs[1][0].mean_goal_distance_mm);
  // Sharing changes the later episodes but never episode 1 (same seeds, nothing shared yet).
  EXPECT_EQ(one.arms[0].runs[0][0].mean_goal_distance_mm,
            one.arms[1].runs[0][0].mean_goal_distance_mm);
}

// Issue 20: greedy evaluation arms and learner variants.
TEST(RunStudy, GreedyOptionAddsAnEvaluationArmBesideEachArmAndLeavesTrainingAlone) {
  const auto plain_cfg = config::LoadConfig(kConfig, {"episode.iterations=100"});
  const auto cfg = config::LoadConfig(
      kConfig, {"episode.iterations=100", "learning.evaluation.greedy_after_episode=true"});
  const std::vector<Arm> arms = {ArmNamed("none/fuzzy"), ArmNamed("score_weighted/fuzzy")};
  StudyOptions o;
  o.seeds = {3, 4};
  const StudyResult plain = RunStudy(plain_cfg, arms, o);
  const StudyResult r = RunStudy(cfg, arms, o);
  ASSERT_EQ(r.arms.size(), 7u);  // 2 x (training, greedy) + random, herder, bound
  EXPECT_EQ(r.arms[0].arm.name, "none/fuzzy");
  EXPECT_EQ(r.arms[1].arm.name, "none/fuzzy@greedy");
  EXPECT_EQ(r.arms[3].arm.name, "score_weighted/fuzzy@greedy");
  for (std::size_t a = 0; a < 2; ++a) {
    const ArmRuns& training = r.arms[2 * a];
    const ArmRuns& greedy = r.arms[2 * a + 1];
    ASSERT_EQ(greedy.runs.size(), 2u);
    for (std::size_t s = 0; s < 2; ++s) {
      ASSERT_EQ(greedy.runs[s].size(), training.runs[s].size());
      for (std::size_t e = 0; e < training.runs[s].size(); ++e) {
        EXPECT_EQ(training.runs[s][e].mean_goal_distance_mm,
                  plain.arms[a].runs[s][e].mean_goal_distance_mm);
        // Same episode seed, so the same start.
        EXPECT_EQ(greedy.runs[s][e].start_goal_distance_mm,
                  training.runs[s][e].start_goal_distance_mm);
        EXPECT_TRUE(greedy.runs[s][e].agents.empty());
      }
    }
    EXPECT_EQ(greedy.mean_distance[0].size(), 100u);
  }
  // The herder comparison covers the greedy arms too.
  const auto match = MatchHerder(r, "herder", 1.1);
  bool greedy_matched = false;
  for (const auto& m : match) greedy_matched |= m.arm == "score_weighted/fuzzy@greedy";
  EXPECT_TRUE(greedy_matched);
}

TEST(Variants, ParseAndCrossEveryArm) {
  const Variant v = ParseVariant("dyna3:learning.q.replay_sweeps=3;learning.q.alpha=0.4");
  EXPECT_EQ(v.name, "dyna3");
  EXPECT_EQ(v.overrides,
            (std::vector<std::string>{"learning.q.replay_sweeps=3", "learning.q.alpha=0.4"}));
  EXPECT_TRUE(ParseVariant("thesis:").overrides.empty());
  EXPECT_THROW(ParseVariant("no colon"), config::ConfigError);
  EXPECT_THROW(ParseVariant(":x=1"), config::ConfigError);
  const auto crossed =
      CrossVariants({ArmNamed("equal/fuzzy"), ArmNamed("none/fuzzy")}, {ParseVariant("t:"), v});
  ASSERT_EQ(crossed.size(), 4u);
  EXPECT_EQ(crossed[0].name, "equal/fuzzy+t");
  EXPECT_EQ(crossed[3].name, "none/fuzzy+dyna3");
  EXPECT_EQ(crossed[3].overrides.back(), "learning.q.alpha=0.4");
  EXPECT_EQ(CrossVariants({ArmNamed("equal/fuzzy")}, {}).front().name, "equal/fuzzy");
}

// The scenarios of issue 4 items 6 and 7 (odor beetle; one heterogeneous agent each): the
// study is a function of the seed list, whatever the number of threads, and the difference
// does change the runs (the heterogeneous team is not the nominal one).
TEST(RunStudy, OdorAndHeterogeneousScenariosAreDeterministicForASeedList) {
  const std::string dir = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/";
  const std::vector<Arm> arms = {ArmNamed("equal/fuzzy"), ArmNamed("score_weighted/fuzzy"),
                                 ArmNamed("wss_normal/fuzzy")};
  const std::vector<std::string> overrides;  // the whole protocol: a run takes milliseconds
  StudyOptions o;
  o.seeds = {2, 7};
  o.with_references = false;
  const StudyResult nominal = RunStudy(config::LoadConfig(kConfig, overrides), arms, o);
  for (const char* name : {"study_odor", "study_hetero_noise", "study_hetero_bias",
                           "study_hetero_slow", "study_hetero_newcomer"}) {
    const auto cfg = config::LoadConfig(dir + name + ".pbtxt", overrides);
    o.jobs = 1;
    const StudyResult one = RunStudy(cfg, arms, o);
    o.jobs = 2;
    const StudyResult two = RunStudy(cfg, arms, o);
    EXPECT_TRUE(SameOutcomes(one, two)) << name;
    EXPECT_FALSE(SameOutcomes(one, nominal)) << name;
  }
}

// Each learned episode carries every agent's expertise score and merge weight, the numbers the
// coordinator computed: equal sharing weights every table 1/3, score-weighted by the scores.
TEST(RunStudy, EpisodesCarryEachAgentsScoreAndMergeWeight) {
  const auto cfg =
      config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/study_hetero_bias.pbtxt",
                         {"episode.iterations=150", "episode.episodes=2"});
  StudyOptions o;
  o.seeds = {4, 5};
  o.with_references = false;
  const auto r = RunStudy(cfg, {ArmNamed("equal/fuzzy"), ArmNamed("score_weighted/fuzzy")}, o);
  bool scores_differ = false;
  for (const auto& arm : r.arms) {
    for (const auto& run : arm.runs) {
      for (const auto& e : run) {
        ASSERT_EQ(e.agents.size(), 3u);
        EXPECT_TRUE(e.shared);
        double score_sum = 0.0, weight_sum = 0.0;
        for (std::size_t i = 0; i < 3; ++i) {
          EXPECT_EQ(e.agents[i].agent_id, i + 1);
          EXPECT_GE(e.agents[i].score, 0.0);
          EXPECT_LE(e.agents[i].score, 1.0);
          score_sum += e.agents[i].score;
          weight_sum += e.agents[i].weight;
        }
        EXPECT_NEAR(weight_sum, 1.0, 1e-9);
        scores_differ = scores_differ || e.agents[0].score != e.agents[1].score;
        for (const auto& a : e.agents) {
          if (arm.arm.name == "equal/fuzzy") {
            EXPECT_NEAR(a.weight, 1.0 / 3.0, 1e-12);
          } else if (score_sum > 0.0) {
            EXPECT_NEAR(a.weight, a.score / score_sum, 1e-9);
          }
        }
      }
    }
  }
  EXPECT_TRUE(scores_differ);  // per-agent credit: the scores are not all equal
}

TEST(ReferencePolicies, TheOdorModelsReferenceIsTheLeaderAndItLeads) {
  const auto cfg =
      config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/study_odor.pbtxt");
  ASSERT_EQ(HandCodedReference(cfg.config.world()), ReferencePolicy::kLeader);
  EXPECT_STREQ(ReferenceName(ReferencePolicy::kLeader), "leader");
  EXPECT_EQ(HandCodedReference(config::LoadConfig(kConfig).config.world()),
            ReferencePolicy::kHerder);
  const std::uint32_t cap = cfg.config.episode().iterations();
  for (std::uint64_t seed = 11; seed <= 15; ++seed) {
    const std::uint64_t es = EpisodeSeed(seed, 1);
    const auto leader = RunReferenceEpisode(cfg, ReferencePolicy::kLeader, es);
    const auto random = RunReferenceEpisode(cfg, ReferencePolicy::kRandom, es);
    ASSERT_TRUE(leader.arrival.has_value()) << "seed " << seed;
    EXPECT_LT(ArrivalOrCap(leader, cap), ArrivalOrCap(random, cap)) << "seed " << seed;
    // Within 1.2x of the nominal bound: the beetle walks at full speed behind the leader.
    EXPECT_LE(*leader.arrival,
              1.2 * StraightLineBound(leader.start_goal_distance_mm, cfg.config.world()))
        << "seed " << seed;
  }
  StudyOptions o;
  o.seeds = {1};
  const auto r =
      RunStudy(config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/study_odor.pbtxt",
                                  {"episode.iterations=50", "episode.episodes=1"}),
               {ArmNamed("none/fuzzy")}, o);
  ASSERT_EQ(r.arms.size(), 4u);
  EXPECT_EQ(r.arms[2].arm.name, "leader");
}

TEST(RunStudy, BadArmOverrideNamesTheArm) {
  const auto cfg = config::LoadConfig(kConfig, {"episode.iterations=10"});
  StudyOptions o;
  o.seeds = {1};
  try {
    RunStudy(cfg, {Arm{"broken", {"learning.q.alpha=7"}, false}}, o);
    FAIL() << "expected ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("broken"), std::string::npos) << e.what();
  }
}

// The e-puck moves at most 1000 steps/s x 0.1288 mm/step x 0.25 s = 32.2 mm per iteration: a
// longer compass step would be clipped to that, so the study refuses it and says why.
TEST(RunStudy, StepLongerThanTheWheelLimitIsRefusedWithTheLimit) {
  const auto cfg = config::LoadConfig(kConfig, {"episode.iterations=10", "episode.episodes=1"});
  StudyOptions o;
  o.seeds = {1};
  o.with_references = false;
  try {
    RunStudy(cfg, {Arm{"long", {"learning.actions.step_mm=60"}, false}}, o);
    FAIL() << "a 60 mm step was accepted";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("long"), std::string::npos) << what;
    EXPECT_NE(what.find("learning.actions.step_mm"), std::string::npos) << what;
    EXPECT_NE(what.find("32.2"), std::string::npos) << what;
  }
  // The limit follows the kinematics: a longer iteration allows the longer step.
  EXPECT_NO_THROW(RunStudy(
      cfg, {Arm{"long", {"learning.actions.step_mm=60", "world.iteration_period_s=0.5"}, false}},
      o));
  EXPECT_NO_THROW(RunStudy(cfg, {Arm{"max", {"learning.actions.step_mm=32.2"}, false}}, o));
}

TEST(RunStudy, EveryShippedStudyConfigPassesTheStudysChecks) {
  StudyOptions o;
  o.seeds = {1};
  o.with_references = false;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(BRIDS_SOURCE_DIR) + "/deploy/config")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("study_", 0) != 0 || entry.path().extension() != ".pbtxt") continue;
    const auto cfg = config::LoadConfig(entry.path(), {"episode.iterations=5", "episode.episodes=1"},
                                        config::Deployment::kInProcess);
    EXPECT_NO_THROW(RunStudy(cfg, {ArmNamed("equal/fuzzy")}, o)) << name;
  }
}

TEST(RunStudy, CompiledRewardGivesTheSameEpisodesAsFuzzylite) {
  const std::vector<Arm> arms = {ArmNamed("score_weighted/fuzzy")};
  StudyOptions o;
  o.seeds = {1, 2};
  o.with_references = false;
  const auto compiled = RunStudy(
      config::LoadConfig(kConfig, {"learning.reward.engine=COMPILED", "episode.episodes=3"}), arms,
      o);
  const auto fuzzylite = RunStudy(
      config::LoadConfig(kConfig, {"learning.reward.engine=FUZZYLITE", "episode.episodes=3"}), arms,
      o);
  ASSERT_EQ(compiled.arms.size(), 1u);
  for (std::size_t s = 0; s < 2; ++s) {
    for (std::size_t e = 0; e < 3; ++e) {
      const auto& c = compiled.arms[0].runs[s][e];
      const auto& f = fuzzylite.arms[0].runs[s][e];
      EXPECT_EQ(c.arrival, f.arrival) << "seed index " << s << " episode " << e + 1;
      EXPECT_NEAR(c.mean_goal_distance_mm, f.mean_goal_distance_mm, 1e-6)
          << "seed index " << s << " episode " << e + 1;
    }
  }
}

TEST(ReferencePolicies, HerderBeatsRandomAndTheBoundIsBelowTheHerder) {
  const auto cfg = config::LoadConfig(kConfig);
  const std::uint32_t cap = cfg.config.episode().iterations();
  double herder_sum = 0.0, bound_sum = 0.0;
  for (std::uint64_t seed = 11; seed <= 15; ++seed) {
    const std::uint64_t es = EpisodeSeed(seed, 1);
    std::vector<double> trace;
    const auto herder = RunReferenceEpisode(cfg, ReferencePolicy::kHerder, es, &trace);
    const auto random = RunReferenceEpisode(cfg, ReferencePolicy::kRandom, es);
    EXPECT_EQ(trace.size(), cap);
    ASSERT_TRUE(herder.arrival.has_value()) << "seed " << seed;
    EXPECT_LT(ArrivalOrCap(herder, cap), ArrivalOrCap(random, cap)) << "seed " << seed;
    EXPECT_LT(herder.mean_goal_distance_mm, random.mean_goal_distance_mm) << "seed " << seed;
    EXPECT_DOUBLE_EQ(herder.start_goal_distance_mm, random.start_goal_distance_mm);
    herder_sum += *herder.arrival;
    bound_sum += StraightLineBound(herder.start_goal_distance_mm, cfg.config.world());
  }
  // The bound is nominal (distance / the insect's speed): the step noise adds displacement, so
  // a single lucky episode can beat it, but not the herder on average.
  EXPECT_LT(bound_sum, herder_sum);
}

TEST(Outputs, CsvsCarryProvenanceAndPlotsDrawThem) {
  const auto cfg = config::LoadConfig(kConfig, {"episode.iterations=60", "episode.episodes=2"});
  StudyOptions o;
  o.seeds = {1, 2};
  const std::vector<Arm> arms = {ArmNamed("equal/fuzzy"), ArmNamed("score_weighted/normal")};
  const auto r = RunStudy(cfg, arms, o);
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test-out" / "study_outputs";
  std::filesystem::remove_all(dir);
  const auto prov = StudyProvenance::Of("study_thesis.pbtxt", o.seeds, {"x=1"});
  WriteStudyCsvs(dir, r, prov);
  std::vector<TracedRun> traced = {TraceRun(cfg, arms[0], 1), TraceRun(cfg, arms[1], 1)};
  EXPECT_EQ(traced[0].frames.size(), 120u);
  WriteTrajectoryCsv(dir / "trajectory.csv", traced, prov);
  WritePolicyCsv(dir / "policy.csv", traced[0], cfg, prov);
  for (const char* f : {"runs.csv", "agents.csv", "agent_scores.csv", "arrival.csv", "distance.csv",
                        "paired.csv", "per_iteration.csv", "trajectory.csv", "policy.csv"}) {
    const std::string label = plots::ProvenanceLabel(dir / f);
    EXPECT_NE(label.find("config=study_thesis.pbtxt"), std::string::npos) << f;
    EXPECT_NE(label.find("seeds=1-2"), std::string::npos) << f;
    EXPECT_NE(label.find("commit="), std::string::npos) << f;
  }
  const auto names = plots::ArmsOf(dir / "arrival.csv");
  ASSERT_EQ(names.size(), 5u);
  EXPECT_EQ(names[0], "equal/fuzzy");
  EXPECT_EQ(names[4], "bound");
  if (std::system("gnuplot -e 'set terminal pngcairo' > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "gnuplot with pngcairo not installed";
  }
  const auto pngs = plots::PlotStudy(dir, dir / "figures");
  EXPECT_GE(pngs.size(), 5u);
  for (const auto& p : pngs) EXPECT_GT(std::filesystem::file_size(p), 1000u) << p;
}

}  // namespace
}  // namespace brids::deploy
