#include "agents/fuzzy/compiled_fis.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "agents/fuzzy/fuzzy_system.hpp"
#include "agents/fuzzy/fuzzy_test_support.hpp"
#include "idl/core/random_stream.hpp"

namespace brids::fuzzy {
namespace {

using ::testing::HasSubstr;
using testing::ReadText;
using testing::ShippedFis;
using testing::TempFis;
using testing::Vertices;

constexpr double kTolerance = 1e-3;

// Random inputs, each uniform over its range widened by 5 % on both sides (so clamping is
// exercised), plus every corner of the grid of term vertices.
std::vector<std::array<double, 3>> Inputs(const FuzzySystem& system, int random_count,
                                          std::uint64_t seed) {
  std::vector<std::array<double, 3>> inputs;
  RandomStream rng(seed, "compiled_fis_test");
  for (int k = 0; k < random_count; ++k) {
    std::array<double, 3> in{};
    for (std::size_t i = 0; i < 3; ++i) {
      const double lo = system.input_min(i);
      const double hi = system.input_max(i);
      in[i] = rng.Uniform(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo));
    }
    inputs.push_back(in);
  }
  const auto& engine = system.engine();
  for (double x : Vertices(*engine.getInputVariable(0))) {
    for (double y : Vertices(*engine.getInputVariable(1))) {
      for (double z : Vertices(*engine.getInputVariable(2))) inputs.push_back({x, y, z});
    }
  }
  return inputs;
}

void ExpectMatchesFuzzylite(const std::filesystem::path& file, int random_count) {
  FuzzySystem reference = FuzzySystem::Load(file);
  ASSERT_EQ(reference.input_count(), 3u);
  reference.SetResolution(10000);
  const CompiledFis compiled = CompiledFis::Compile(reference);
  EXPECT_EQ(compiled.input_count(), 3u);
  EXPECT_EQ(compiled.output_default(), reference.output_default());
  double worst = 0.0;
  for (const auto& in : Inputs(reference, random_count, 20240601)) {
    const double expected = reference.Evaluate(in);
    const double got = compiled.Evaluate(in);
    ASSERT_TRUE(std::isfinite(got));
    ASSERT_NEAR(got, expected, kTolerance) << in[0] << " " << in[1] << " " << in[2];
    worst = std::max(worst, std::abs(got - expected));
  }
  ::testing::Test::RecordProperty("max_abs_difference", std::to_string(worst));
}

// The lean path (both shipped files take it) against the general path (Path::kGeneral): the
// same formulas, rounded differently. Seeded random inputs (5 % beyond the ranges), every
// vertex-grid corner, and each input at every vertex, one ulp either side and beyond the
// range ends, the others random.
void ExpectLeanMatchesGeneral(const std::filesystem::path& file, int random_count) {
  const FuzzySystem system = FuzzySystem::Load(file);
  const CompiledFis lean = CompiledFis::Compile(system);
  const CompiledFis general = CompiledFis::Compile(system, CompiledFis::Path::kGeneral);
  ASSERT_TRUE(lean.fast_path());
  EXPECT_FALSE(general.fast_path());
  std::vector<std::array<double, 3>> inputs = Inputs(system, random_count, 20260101);
  RandomStream rng(11, "compiled_fis_test/lean");
  const auto& engine = system.engine();
  for (std::size_t i = 0; i < 3; ++i) {
    const double lo = system.input_min(i);
    const double hi = system.input_max(i);
    std::vector<double> xs{lo - 1.0, hi + 1.0, std::nextafter(lo, -1e300),
                           std::nextafter(hi, 1e300)};
    for (double v : Vertices(*engine.getInputVariable(i))) {
      xs.insert(xs.end(), {v, std::nextafter(v, -1e300), std::nextafter(v, 1e300)});
    }
    for (int other = 0; other < 50; ++other) {
      std::array<double, 3> in{};
      for (std::size_t j = 0; j < 3; ++j)
        in[j] = rng.Uniform(system.input_min(j), system.input_max(j));
      for (double x : xs) {
        in[i] = x;
        inputs.push_back(in);
      }
    }
  }
  double worst = 0.0;
  for (const auto& in : inputs) {
    const double a = lean.Evaluate(in);
    const double b = general.Evaluate(in);
    ASSERT_NEAR(a, b, 1e-12) << in[0] << " " << in[1] << " " << in[2];
    worst = std::max(worst, std::abs(a - b));
  }
  ::testing::Test::RecordProperty("max_abs_lean_general", std::to_string(worst));
}

TEST(CompiledFis, ShippedSystemsTakeTheLeanPathAndItMatchesTheGeneralPath) {
  ExpectLeanMatchesGeneral(ShippedFis("reward.fis"), 100000);
  ExpectLeanMatchesGeneral(ShippedFis("expertise.fis"), 100000);
}

// A system of the lean path's shape that differs from the shipped ones: term heights below 1
// on an input, a vertical edge rising inside a range (the edge point is on the plateau), an
// input term that alone covers a segment, rules that skip one or two inputs (any input), cells
// with many rules (a long cell's tail) and the output terms declared out of their order along
// the axis (the chain is found by the pair segments).
const char* const kLeanFis = R"([System]
NumInputs=3
NumOutputs=1
NumRules=10
Name='lean'
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
NumMFs=2
Name='a'
Range=[0 1]
MF1='lo':'trapmf',[0 0 0.2 0.5]
MF2='hi':'trapmf',[0.2 0.5 1 1 0.8]

[Input2]
NumMFs=2
Name='b'
Range=[-5 5]
MF1='neg':'trimf',[-5 -5 0]
MF2='pos':'trapmf',[0 0 5 5]

[Input3]
NumMFs=2
Name='c'
Range=[0 10]
MF1='low':'trimf',[0 0 6 0.9]
MF2='high':'trimf',[4 10 10]

[Output1]
NumMFs=4
Name='y'
Range=[0 3]
Default=1.5
MF1='H':'trimf',[1 2 3]
MF2='L':'trimf',[0 0 1]
MF3='T':'trimf',[2 3 3]
MF4='M':'trimf',[0 1 2]

[Rules]
1 1 1, 2 (1) : 1
2 0 0, 3 (1) : 1
0 2 2, 1 (1) : 1
1 2 0, 4 (1) : 1
2 1 2, 4 (1) : 1
2 2 1, 2 (1) : 1
1 1 2, 1 (1) : 1
0 0 1, 4 (1) : 1
2 2 2, 3 (1) : 1
1 2 1, 1 (1) : 1
)";

TEST(CompiledFis, LeanPathOfAnotherShapeMatchesFuzzyliteAndTheGeneralPath) {
  TempFis fis("compiled_lean", kLeanFis);
  ExpectLeanMatchesGeneral(fis.path(), 20000);
  ExpectMatchesFuzzylite(fis.path(), 1000);
  // At every vertex and range end and 1e-4 either side (fuzzylite compares with a 1e-6
  // tolerance, which moves the vertical edge at b = 0 by up to 1e-6).
  FuzzySystem reference = FuzzySystem::Load(fis.path());
  reference.SetResolution(10000);
  const CompiledFis compiled = CompiledFis::Compile(reference);
  ASSERT_TRUE(compiled.fast_path());
  std::array<std::vector<double>, 3> xs;
  for (std::size_t i = 0; i < 3; ++i) {
    for (double v : Vertices(*reference.engine().getInputVariable(i))) {
      xs[i].insert(xs[i].end(), {v, v - 1e-4, v + 1e-4});
    }
  }
  for (double a : xs[0]) {
    for (double b : xs[1]) {
      for (double c : xs[2]) {
        const std::array<double, 3> in{a, b, c};
        ASSERT_NEAR(compiled.Evaluate(in), reference.Evaluate(in), kTolerance)
            << a << " " << b << " " << c;
      }
    }
  }
}

TEST(CompiledFis, RewardMatchesFuzzyliteAtResolution10000) {
  ExpectMatchesFuzzylite(ShippedFis("reward.fis"), 1000);
}

TEST(CompiledFis, ExpertiseMatchesFuzzyliteAtResolution10000) {
  ExpectMatchesFuzzylite(ShippedFis("expertise.fis"), 1000);
}

// Rule weights, "or" rules, the "not" hedge, a trapezoid output term and a height below 1,
// none of which the shipped files use.
TEST(CompiledFis, WeightsOrRulesNotHedgeAndHeightsMatchFuzzylite) {
  const std::string text = R"(# test system
[System]
NumInputs=3
NumOutputs=1
NumRules=4
Name='t'
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
NumMFs=2
Name='a'
Range=[0 1]
MF1='lo':'trapmf',[0 0 0.3 0.6]
MF2='hi':'trimf',[0.4 0.8 1]

[Input2]
NumMFs=2
Name='b'
Range=[-5 5]
MF1='neg':'trimf',[-5 -5 0]
MF2='pos':'trapmf',[-1 2 5 5]

[Input3]
NumMFs=1
Name='c'
Range=[0 10]
MF1='mid':'trimf',[0 5 10]

[Output1]
NumMFs=3
Name='y'
Range=[-2 3]
Default=0.25
MF1='small':'trapmf',[-2 -1.5 -0.5 0.5]
MF2='mid':'trimf',[-0.5 0.5 1.5 0.7]
MF3='big':'trimf',[1 2.5 3]

[Rules]
1 1 0, 1 (0.8) : 1
2 -1 0, 3 (1) : 2
-1 2 1, 2 (0.6) : 1
0 1 -1, 3 (0.3) : 1
)";
  TempFis fis("compiled_general", text);
  ExpectMatchesFuzzylite(fis.path(), 1000);
  EXPECT_FALSE(CompiledFis::Compile(FuzzySystem::Load(fis.path())).fast_path());
}

// The per-input segment lookup and the per-cell rule lists at their edges: each input exactly
// at every term vertex, one ulp either side of it, at both range ends and beyond them (clamped,
// so the answer equals the range end's exactly), the other inputs at seeded random values.
void ExpectEdgesMatchFuzzylite(const std::filesystem::path& file) {
  FuzzySystem reference = FuzzySystem::Load(file);
  ASSERT_EQ(reference.input_count(), 3u);
  reference.SetResolution(10000);
  const CompiledFis compiled = CompiledFis::Compile(reference);
  RandomStream rng(7, "compiled_fis_test/edges");
  const auto& engine = reference.engine();
  for (std::size_t i = 0; i < 3; ++i) {
    const double lo = reference.input_min(i);
    const double hi = reference.input_max(i);
    std::vector<double> xs;
    for (double v : Vertices(*engine.getInputVariable(i))) {
      xs.insert(xs.end(), {v, std::nextafter(v, -1e300), std::nextafter(v, 1e300)});
    }
    for (int other = 0; other < 20; ++other) {
      std::array<double, 3> in{};
      for (std::size_t j = 0; j < 3; ++j) {
        in[j] = rng.Uniform(reference.input_min(j), reference.input_max(j));
      }
      for (double x : xs) {
        in[i] = x;
        ASSERT_NEAR(compiled.Evaluate(in), reference.Evaluate(in), kTolerance)
            << "input " << i << " at " << x << "; " << in[0] << " " << in[1] << " " << in[2];
      }
      in[i] = lo;
      const double at_lo = compiled.Evaluate(in);
      in[i] = hi;
      const double at_hi = compiled.Evaluate(in);
      for (double below : {lo - 0.01 * (hi - lo), std::nextafter(lo, -1e300), -1e300}) {
        in[i] = below;
        EXPECT_EQ(compiled.Evaluate(in), at_lo) << "input " << i << " at " << below;
        ASSERT_NEAR(compiled.Evaluate(in), reference.Evaluate(in), kTolerance);
      }
      for (double above : {hi + 0.01 * (hi - lo), std::nextafter(hi, 1e300), 1e300}) {
        in[i] = above;
        EXPECT_EQ(compiled.Evaluate(in), at_hi) << "input " << i << " at " << above;
        ASSERT_NEAR(compiled.Evaluate(in), reference.Evaluate(in), kTolerance);
      }
    }
  }
}

TEST(CompiledFis, RewardMatchesFuzzyliteAtBreakpointsAndRangeEnds) {
  ExpectEdgesMatchFuzzylite(ShippedFis("reward.fis"));
}

TEST(CompiledFis, ExpertiseMatchesFuzzyliteAtBreakpointsAndRangeEnds) {
  ExpectEdgesMatchFuzzylite(ShippedFis("expertise.fis"));
}

// Vertical term edges inside an input's range (the edge point belongs to the plateau, as in
// fuzzylite), a term that is non-zero only on one segment, rules that skip an input, weights
// above 1 (the clip level then exceeds the term: the closed-form centroid clamps it) and an
// output that is a partition of unity on [0, 2] (closed form) but not on [2, 4] (a trapezoid
// of height 0.7 and a triangle: the general envelope).
const char* const kEdgesFis = R"([System]
NumInputs=3
NumOutputs=1
NumRules=7
Name='edges'
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
NumMFs=3
Name='a'
Range=[0 1]
MF1='lo':'trapmf',[0 0 0.3 0.3]
MF2='mid':'trapmf',[0.3 0.3 0.6 0.8]
MF3='hi':'trimf',[0.6 0.8 1]

[Input2]
NumMFs=3
Name='b'
Range=[-1 1]
MF1='neg':'trimf',[-1 -1 0]
MF2='pos':'trimf',[0 1 1]
MF3='spot':'trimf',[-0.2 0 0.2]

[Input3]
NumMFs=2
Name='c'
Range=[0 10]
MF1='low':'trapmf',[0 0 4 6]
MF2='high':'trapmf',[4 6 10 10]

[Output1]
NumMFs=5
Name='y'
Range=[0 4]
Default=1
MF1='L':'trimf',[0 0 1]
MF2='M':'trimf',[0 1 2]
MF3='H':'trimf',[1 2 2]
MF4='T':'trapmf',[2 2.5 3 3.5]
MF5='U':'trimf',[2.2 3.6 4]

[Rules]
1 1 1, 1 (1) : 1
1 2 0, 2 (0.5) : 1
2 3 2, 3 (2) : 1
2 0 1, 4 (1) : 1
3 2 0, 5 (1.5) : 1
3 1 2, 2 (1) : 1
0 3 0, 1 (0.7) : 1
)";

TEST(CompiledFis, VerticalEdgesSkippedInputsAndMixedOutputSegmentsMatchFuzzylite) {
  TempFis fis("compiled_edges", kEdgesFis);
  ExpectMatchesFuzzylite(fis.path(), 1000);
  FuzzySystem reference = FuzzySystem::Load(fis.path());
  reference.SetResolution(10000);
  const CompiledFis compiled = CompiledFis::Compile(reference);
  EXPECT_FALSE(compiled.fast_path());  // weights, a vertical edge falling inside a range
  // Exactly at the vertical edges 0.3 (lo's right edge, mid's left edge) and 0.6/0.8 and one
  // step (1e-4, beyond fuzzylite's 1e-6 comparison tolerance) either side.
  for (double a : {0.3, 0.3 - 1e-4, 0.3 + 1e-4, 0.6, 0.8, 0.0, 1.0}) {
    for (double b : {-1.0, -0.2, -0.1, 0.0, 0.1, 0.2, 1.0}) {
      for (double c : {0.0, 4.0, 5.0, 6.0, 10.0}) {
        const std::array<double, 3> in{a, b, c};
        ASSERT_NEAR(compiled.Evaluate(in), reference.Evaluate(in), kTolerance)
            << a << " " << b << " " << c;
      }
    }
  }
}

TEST(CompiledFis, NonFiniteInputIsRejectedNamingTheInput) {
  const CompiledFis compiled = CompiledFis::Compile(FuzzySystem::Load(ShippedFis("reward.fis")));
  try {
    compiled.Evaluate(std::array<double, 3>{std::numeric_limits<double>::quiet_NaN(), 0, 0});
    ADD_FAILURE() << "NaN accepted";
  } catch (const FuzzyError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'delta_distance'"));
    EXPECT_THAT(e.what(), HasSubstr("NaN"));
  }
  EXPECT_THROW(compiled.Evaluate(std::array<double, 4>{0, 0, 0, 0}), FuzzyError);
}

TEST(CompiledFis, ClampsLikeFuzzySystemAndGivesTheDefaultWhereNoRuleFires) {
  const FuzzySystem reward = FuzzySystem::Load(ShippedFis("reward.fis"));
  const CompiledFis compiled = CompiledFis::Compile(reward);
  EXPECT_EQ(compiled.Evaluate(std::array<double, 3>{-50, 0, 99999}), reward.output_default());
  EXPECT_EQ(compiled.Evaluate(std::array<double, 3>{50, 400, 7000}),
            compiled.Evaluate(std::array<double, 3>{10, 360, 3000}));
}

TEST(CompiledFis, WhatCannotBeCompiledExactlyIsRejected) {
  const std::string text = ReadText(ShippedFis("expertise.fis"));
  auto error_of = [](const std::string& tag, const std::string& fis) -> std::string {
    TempFis file(tag, fis);
    const FuzzySystem system = FuzzySystem::Load(file.path());
    try {
      CompiledFis::Compile(system);
    } catch (const FuzzyError& e) {
      return e.what();
    }
    return "<no error>";
  };
  std::string gauss = text;
  gauss.replace(gauss.find("'trimf',[0.8 1 1]"), 17, "'gaussmf',[0.1 1]");
  EXPECT_THAT(error_of("gauss", gauss), HasSubstr("cannot compile"));
  EXPECT_THAT(error_of("gauss", gauss), HasSubstr("'A'"));
  std::string prod = text;
  prod.replace(prod.find("AndMethod='min'"), 15, "AndMethod='prod'");
  EXPECT_THAT(error_of("prod", prod), HasSubstr("conjunction"));
  std::string bisector = text;
  bisector.replace(bisector.find("'centroid'"), 10, "'bisector'");
  EXPECT_THAT(error_of("bisector", bisector), HasSubstr("Centroid"));
  std::string very = text;  // hedge "very" is code x.2 in the FIS format
  very.replace(very.find("3 3 0, 1 (1) : 1"), 16, "3.2 3 0, 1 (1) : 1");
  EXPECT_THAT(error_of("very", very), HasSubstr("hedge"));
}

// Evaluate is const and shares nothing mutable: two threads on one evaluator agree with a
// single-threaded run.
TEST(CompiledFis, ConcurrentEvaluationGivesTheSameAnswers) {
  const FuzzySystem reward = FuzzySystem::Load(ShippedFis("reward.fis"));
  const CompiledFis compiled = CompiledFis::Compile(reward);
  const auto inputs = Inputs(reward, 2000, 99);
  std::vector<double> expected;
  for (const auto& in : inputs) expected.push_back(compiled.Evaluate(in));
  std::array<std::vector<double>, 2> got;
  std::vector<std::thread> threads;
  for (auto& out : got) {
    threads.emplace_back([&compiled, &inputs, &out] {
      for (const auto& in : inputs) out.push_back(compiled.Evaluate(in));
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(got[0], expected);
  EXPECT_EQ(got[1], expected);
}

}  // namespace
}  // namespace brids::fuzzy
