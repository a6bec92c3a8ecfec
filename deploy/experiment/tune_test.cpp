#include "deploy/experiment/tune.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace brids::deploy {
namespace {

const std::string kConfig = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/study_thesis.pbtxt";

std::string GridError(const std::string& text) {
  try {
    ParseTuneGrid(text, "grid.txt");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TuneGrid, ParsesKeysFactorsAndAlternatives) {
  const TuneGrid g = ParseTuneGrid(
      "# a comment\n"
      "arms: equal/fuzzy score_weighted/fuzzy   # trailing comment\n"
      "passes: 2\n"
      "min_gain: 1.5\n"
      "\n"
      "factor step: learning.actions.step_mm=30 | learning.actions.step_mm=45\n"
      "factor bins: - | learning.state.distance_to_surface=true "
      "learning.state.distance_edges_mm=10,30\n",
      "grid.txt");
  EXPECT_EQ(g.arms, (std::vector<std::string>{"equal/fuzzy", "score_weighted/fuzzy"}));
  EXPECT_EQ(g.passes, 2u);
  EXPECT_DOUBLE_EQ(g.min_gain, 1.5);
  ASSERT_EQ(g.factors.size(), 2u);
  EXPECT_EQ(g.factors[0].name, "step");
  ASSERT_EQ(g.factors[0].alternatives.size(), 2u);
  EXPECT_EQ(g.factors[0].alternatives[1],
            (std::vector<std::string>{"learning.actions.step_mm=45"}));
  EXPECT_TRUE(g.factors[1].alternatives[0].empty());  // '-': no override
  EXPECT_EQ(g.factors[1].alternatives[1].size(), 2u);
  EXPECT_EQ(ChoiceOverrides(g, {1, 1}),
            (std::vector<std::string>{"learning.actions.step_mm=45",
                                      "learning.state.distance_to_surface=true",
                                      "learning.state.distance_edges_mm=10,30"}));
  EXPECT_THROW(ChoiceOverrides(g, {2, 0}), std::out_of_range);
}

TEST(TuneGrid, ErrorsNameTheLine) {
  const std::string arms = "arms: equal/fuzzy\n";
  EXPECT_NE(GridError(arms + "bogus: 1\n").find("grid.txt:2: unknown key 'bogus'"),
            std::string::npos);
  EXPECT_NE(GridError("arms: nope/fuzzy\n").find("grid.txt:1: arms: unknown arm 'nope/fuzzy'"),
            std::string::npos);
  EXPECT_NE(GridError(arms + "factor a: x.y\n").find("grid.txt:2: factor 'a': 'x.y' is not"),
            std::string::npos);
  EXPECT_NE(GridError(arms + "factor a: a.b=1 |  | a.b=2\n").find("empty alternative"),
            std::string::npos);
  EXPECT_NE(GridError(arms + "factor a: a.b=1 |\n").find("empty alternative"), std::string::npos);
  EXPECT_NE(GridError(arms + "factor a: a.b=1\nfactor a: a.b=2\n")
                .find("grid.txt:3: factor 'a' "
                      "given twice"),
            std::string::npos);
  EXPECT_NE(GridError(arms + "passes: 0\nfactor a: a.b=1\n").find("passes"), std::string::npos);
  EXPECT_NE(GridError(arms + "passes: 2x\nfactor a: a.b=1\n").find("passes"), std::string::npos);
  EXPECT_NE(GridError("factor a: a.b=1\n").find("no 'arms:'"), std::string::npos);
  EXPECT_NE(GridError(arms).find("no 'factor'"), std::string::npos);
  EXPECT_NE(GridError(arms + "just words\n").find("grid.txt:2: expected 'key: value'"),
            std::string::npos);
}

TuneGrid Grid(std::size_t factors, std::size_t levels, unsigned passes = 3) {
  TuneGrid g;
  g.arms = {"equal/fuzzy"};
  g.passes = passes;
  for (std::size_t f = 0; f < factors; ++f) {
    TuneFactor tf;
    tf.name = "f" + std::to_string(f);
    for (std::size_t l = 0; l < levels; ++l)
      tf.alternatives.push_back({tf.name + "=" + std::to_string(l)});
    g.factors.push_back(tf);
  }
  return g;
}

TEST(CoordinateDescent, FindsTheOptimumOfASeparableObjectiveWithoutRepeats) {
  const TuneGrid g = Grid(2, 3);
  std::size_t calls = 0;
  const auto r = CoordinateDescent(g, [&](TuneEvaluation& e) {
    ++calls;
    const double a = static_cast<double>(e.choice[0]) - 2.0;
    const double b = static_cast<double>(e.choice[1]) - 1.0;
    e.objective = a * a + b * b;
  });
  EXPECT_EQ(r.best, (TuneChoice{2, 1}));
  EXPECT_DOUBLE_EQ(r.best_objective, 0.0);
  EXPECT_EQ(r.passes_run, 2u);  // the second pass finds no move and stops
  // start + pass 1 (2 + 2) + pass 2 (2 new for f0; f1's two were seen in pass 1)
  EXPECT_EQ(r.evaluations.size(), 7u);
  EXPECT_EQ(calls, r.evaluations.size());
  std::set<TuneChoice> unique;
  for (const auto& e : r.evaluations) unique.insert(e.choice);
  EXPECT_EQ(unique.size(), r.evaluations.size());
  EXPECT_EQ(r.evaluations.front().choice, (TuneChoice{0, 0}));
  EXPECT_TRUE(r.evaluations.front().accepted);
  EXPECT_EQ(r.evaluations.front().moved, "");
}

// A coupled objective: factor 0 only pays once factor 1 has moved, so a second pass is needed,
// and a limit of one pass stops before it.
TEST(CoordinateDescent, SecondPassFollowsACoupledObjectiveAndPassesBoundIt) {
  const std::map<TuneChoice, double> table = {
      {{0, 0}, 10},
      {{1, 0}, 11},
      {{0, 1}, 9},
      {{1, 1}, 5},
  };
  auto eval = [&](TuneEvaluation& e) { e.objective = table.at(e.choice); };
  const auto two = CoordinateDescent(Grid(2, 2, 3), eval);
  EXPECT_EQ(two.best, (TuneChoice{1, 1}));
  EXPECT_DOUBLE_EQ(two.best_objective, 5.0);
  const auto one = CoordinateDescent(Grid(2, 2, 1), eval);
  EXPECT_EQ(one.best, (TuneChoice{0, 1}));
  EXPECT_EQ(one.passes_run, 1u);
  // min_gain: a gain of 1 (10 -> 9) is not enough when more than 1 is required.
  TuneGrid strict = Grid(2, 2, 3);
  strict.min_gain = 1.0;
  const auto none = CoordinateDescent(strict, eval);
  EXPECT_EQ(none.best, (TuneChoice{0, 0}));
}

TEST(FrozenConfig, TheWrittenFileLoadsWithTheChosenValues) {
  TuneGrid g;
  g.arms = {"equal/fuzzy"};
  g.factors = {
      {"step", {{"learning.actions.step_mm=30"}, {"learning.actions.step_mm=45"}}},
      {"eps",
       {{"learning.q.epsilon=0.1"}, {"learning.q.epsilon=0.3", "learning.q.epsilon_decay=0.5"}}}};
  const std::string text =
      FrozenConfigText(g, {1, 1}, {"learning.reward.credit=TEAM"}, kConfig, "# header line\n");
  EXPECT_EQ(text.rfind("# header line\n", 0), 0u);
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test-out" / "frozen";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "frozen.pbtxt") << text;
  const auto c = config::LoadConfig(dir / "frozen.pbtxt").config;
  EXPECT_DOUBLE_EQ(c.learning().actions().step_mm(), 45);
  EXPECT_DOUBLE_EQ(c.learning().q().epsilon(), 0.3);
  EXPECT_DOUBLE_EQ(c.learning().q().epsilon_decay(), 0.5);
  EXPECT_EQ(c.learning().reward().credit(), config::Reward::TEAM);
  // The rest comes from the base.
  const auto base = config::LoadConfig(kConfig).config;
  EXPECT_EQ(c.learning().reward().engine(), base.learning().reward().engine());
  EXPECT_DOUBLE_EQ(c.world().insect().speed_mm(), base.world().insect().speed_mm());
}

// The frozen study models change learning choices only: the world (insect model, robots, goal,
// start layout) and with it the herder are the thesis reconstruction's.
TEST(FrozenConfig, ShippedFrozenModelsKeepTheWorldOfTheBase) {
  const auto base = config::LoadConfig(kConfig).config;
  for (const char* name : {"study_frozen.pbtxt", "study_frozen_team.pbtxt"}) {
    const auto frozen =
        config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/" + name).config;
    EXPECT_EQ(frozen.world().DebugString(), base.world().DebugString()) << name;
    EXPECT_EQ(frozen.episode().episodes(), base.episode().episodes()) << name;
    EXPECT_EQ(frozen.episode().iterations(), base.episode().iterations()) << name;
    EXPECT_NE(frozen.learning().DebugString(), base.learning().DebugString()) << name;
  }
}

ArmRuns Arrivals(const std::string& name, const std::vector<std::vector<std::uint32_t>>& runs,
                 bool reference = false) {
  ArmRuns a;
  a.arm = {name, {}, reference};
  for (const auto& seed : runs) {
    std::vector<EpisodeOutcome> eps;
    for (const std::uint32_t v : seed) {
      EpisodeOutcome o;
      if (v < 500) o.arrival = v;
      eps.push_back(o);
    }
    a.runs.push_back(eps);
  }
  return a;
}

TEST(MatchHerder, KnownRatiosExcessAndFirstMatch) {
  StudyResult r;
  r.iterations = 500;
  r.episodes = 3;
  // Three seeds, three episodes; herder 100 everywhere, so 1.1 x herder = 110.
  r.arms.push_back(Arrivals("a", {{500, 120, 100}, {500, 110, 104}, {500, 130, 106}}));
  r.arms.push_back(Arrivals("herder", {{100, 100, 100}, {100, 100, 100}, {100, 100, 100}}, true));
  const auto rows = MatchHerder(r, "herder", 1.1);
  ASSERT_EQ(rows.size(), 3u);  // references are not matched against themselves
  EXPECT_DOUBLE_EQ(rows[0].learned_mean, 500.0);
  EXPECT_DOUBLE_EQ(rows[0].ratio, 5.0);
  EXPECT_DOUBLE_EQ(rows[0].success_rate, 0.0);
  EXPECT_DOUBLE_EQ(rows[1].ratio, 1.2);
  EXPECT_NEAR(rows[1].excess.mean, 10.0, 1e-9);
  EXPECT_NEAR(rows[2].ratio, 1.0333333333, 1e-9);
  EXPECT_NEAR(rows[2].excess.mean, -6.6666666667, 1e-9);
  // excess {-10, -6, -4}: sd 3.0551, t(0.975, 2) 4.3027 -> half width 7.59, so hi > 0.
  EXPECT_GT(rows[2].excess.hi(), 0.0);
  const FirstMatch f = FirstHerderMatch(rows, "a");
  EXPECT_EQ(f.mean_within, 3u);
  EXPECT_EQ(f.interval_within, 0u);
  EXPECT_EQ(f.success_reached, 2u);  // every seed arrives from episode 2 on
  EXPECT_EQ(FirstHerderMatch(rows, "a", 1.01).success_reached, 0u);
  EXPECT_THROW(MatchHerder(r, "leader", 1.1), std::invalid_argument);
  r.arms.push_back(Arrivals("short", {{100, 100, 100}}));
  EXPECT_THROW(MatchHerder(r, "herder", 1.1), std::invalid_argument);
}

TEST(RunTune, DeterministicForASeedListAndTheObjectiveIsTheStudysMean) {
  const auto cfg = config::LoadConfig(kConfig, {"episode.iterations=120", "episode.episodes=2"});
  TuneGrid g;
  g.arms = {"equal/fuzzy", "score_weighted/fuzzy"};
  g.passes = 2;
  g.factors = {{"step", {{"learning.actions.step_mm=30"}, {"learning.actions.step_mm=15"}}},
               {"q0", {{"learning.q.initial_q=0"}, {"learning.q.initial_q=1"}}}};
  const std::vector<std::uint64_t> seeds = {1001, 1002, 1003};
  const auto one = RunTune(cfg, g, seeds, 1);
  const auto two = RunTune(cfg, g, seeds, 2);
  ASSERT_EQ(one.evaluations.size(), two.evaluations.size());
  for (std::size_t i = 0; i < one.evaluations.size(); ++i) {
    EXPECT_EQ(one.evaluations[i].choice, two.evaluations[i].choice) << i;
    EXPECT_EQ(one.evaluations[i].objective, two.evaluations[i].objective) << i;
  }
  EXPECT_EQ(one.best, two.best);
  // The start point's objective is the mean of the two arms' last-episode mean arrival.
  StudyOptions o;
  o.seeds = seeds;
  o.with_references = false;
  std::vector<Arm> arms;
  for (const auto& a : DefaultArms()) {
    if (a.name == "equal/fuzzy" || a.name == "score_weighted/fuzzy") arms.push_back(a);
  }
  auto start = cfg;
  for (const auto& ov : ChoiceOverrides(g, {0, 0})) config::ApplyOverride(start.config, ov);
  const auto study = RunStudy(start, arms, o);
  const double expected = 0.5 * (Summarize(study.arms[0], 120).back().arrival.mean +
                                 Summarize(study.arms[1], 120).back().arrival.mean);
  EXPECT_DOUBLE_EQ(one.evaluations.front().objective, expected);
  EXPECT_EQ(one.evaluations.front().arms.size(), 2u);
  // The best is no worse than anything evaluated.
  for (const auto& e : one.evaluations) EXPECT_LE(one.best_objective, e.objective);
  // A candidate that does not apply names itself.
  g.factors[1].alternatives.push_back({"learning.q.initial_qq=1"});
  try {
    RunTune(cfg, g, seeds, 1);
    FAIL() << "expected ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("initial_qq"), std::string::npos) << e.what();
  }
}

TEST(RunTune, TheObjectiveIsTheTrainingEpisodesEvenWithGreedyEvaluationOn) {
  const auto cfg = config::LoadConfig(kConfig, {"episode.iterations=120", "episode.episodes=2"});
  const auto greedy =
      config::LoadConfig(kConfig, {"episode.iterations=120", "episode.episodes=2",
                                   "learning.evaluation.greedy_after_episode=true"});
  TuneGrid g;
  g.arms = {"equal/fuzzy", "score_weighted/fuzzy"};
  g.passes = 1;
  g.factors = {{"q0", {{"learning.q.initial_q=0"}}}};
  const std::vector<std::uint64_t> seeds = {1001, 1002};
  const auto plain = RunTune(cfg, g, seeds, 1);
  const auto with = RunTune(greedy, g, seeds, 1);
  ASSERT_EQ(with.evaluations.size(), 1u);
  EXPECT_EQ(with.evaluations[0].arms.size(), 2u);
  EXPECT_EQ(with.evaluations[0].objective, plain.evaluations[0].objective);
}

}  // namespace
}  // namespace brids::deploy
