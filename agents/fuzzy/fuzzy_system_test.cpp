#include "agents/fuzzy/fuzzy_system.hpp"

#include <fl/Headers.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "agents/fuzzy/fuzzy_test_support.hpp"
#include "idl/core/random_stream.hpp"

// fuzzylite 6.0's Engine::configure leaks the norms it has built when a later part of the
// configuration throws (e.g. an unknown DefuzzMethod in a corrupted file): a leak inside the
// library on its error path, not in BRIDS. The sanitizer build ignores leaks from it.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfuzzylite.so\n"; }

namespace brids::fuzzy {
namespace {

using ::testing::HasSubstr;
using testing::Peak;
using testing::ReadText;
using testing::ShippedFis;
using testing::TempFis;
using testing::Vertices;

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    FuzzySystem::Load(path);
  } catch (const FuzzyError& e) {
    return e.what();
  }
  return "<no error>";
}

// Replaces the first occurrence of 'from' (which must exist) in 'text'.
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(FuzzySystemLoad, RewardHas69RulesAndTheInputsInContractOrder) {
  const FuzzySystem reward = FuzzySystem::Load(ShippedFis("reward.fis"));
  EXPECT_EQ(reward.rule_count(), 69u);
  ASSERT_EQ(reward.input_count(), 3u);
  EXPECT_EQ(reward.input_name(0), "delta_distance");
  EXPECT_EQ(reward.input_name(1), "angle");
  EXPECT_EQ(reward.input_name(2), "distance");
  EXPECT_EQ(reward.input_min(1), 0.0);
  EXPECT_EQ(reward.input_max(1), 360.0);
  EXPECT_EQ(reward.output_name(), "reward");
  EXPECT_EQ(reward.output_min(), -1.0);
  EXPECT_EQ(reward.output_max(), 1.0);
  EXPECT_EQ(reward.resolution(), 100);
  EXPECT_THROW(reward.input_name(3), FuzzyError);
}

TEST(FuzzySystemLoad, ExpertiseHas15RulesAndTheInputsInContractOrder) {
  const FuzzySystem expertise = FuzzySystem::Load(ShippedFis("expertise.fis"));
  EXPECT_EQ(expertise.rule_count(), 15u);
  ASSERT_EQ(expertise.input_count(), 3u);
  EXPECT_EQ(expertise.input_name(0), "avg_reward");
  EXPECT_EQ(expertise.input_name(1), "positive_fraction");
  EXPECT_EQ(expertise.input_name(2), "abs_avg_reward");
  EXPECT_EQ(expertise.output_name(), "score");
  EXPECT_EQ(expertise.output_min(), 0.0);
  EXPECT_EQ(expertise.output_max(), 1.0);
}

// A grid over each input: 'steps' even steps from 5 % below to 5 % above the range, plus every
// term vertex and the range ends.
std::vector<std::vector<double>> Grid(const FuzzySystem& system, int steps) {
  std::vector<std::vector<double>> axes;
  for (std::size_t i = 0; i < system.input_count(); ++i) {
    const double lo = system.input_min(i);
    const double hi = system.input_max(i);
    const double margin = 0.05 * (hi - lo);
    std::vector<double> axis = Vertices(*system.engine().getInputVariable(i));
    for (int k = 0; k <= steps; ++k) {
      axis.push_back(lo - margin + (hi - lo + 2 * margin) * k / steps);
    }
    axes.push_back(axis);
  }
  return axes;
}

void ExpectFiniteAndInRangeOnGrid(const std::string& file, int steps) {
  const FuzzySystem system = FuzzySystem::Load(ShippedFis(file));
  const auto axes = Grid(system, steps);
  ASSERT_EQ(axes.size(), 3u);
  std::size_t count = 0;
  for (double x : axes[0]) {
    for (double y : axes[1]) {
      for (double z : axes[2]) {
        const std::array<double, 3> in{x, y, z};
        const double out = system.Evaluate(in);
        ASSERT_TRUE(std::isfinite(out)) << x << " " << y << " " << z;
        ASSERT_GE(out, system.output_min()) << x << " " << y << " " << z;
        ASSERT_LE(out, system.output_max()) << x << " " << y << " " << z;
        ++count;
      }
    }
  }
  EXPECT_GT(count, 10000u);
}

TEST(FuzzySystemEvaluate, RewardFiniteAndInRangeOverDenseGrid) {
  ExpectFiniteAndInRangeOnGrid("reward.fis", 32);
}

TEST(FuzzySystemEvaluate, ExpertiseFiniteAndInRangeOverDenseGrid) {
  ExpectFiniteAndInRangeOnGrid("expertise.fis", 30);
}

// At the peak inputs of a rule's antecedent terms (every term peak for an input the rule does
// not use), the output lies inside the support of the rule's output term. Where another rule
// has the same antecedent and a different output (table 3.2 rules 10 and 12), both fire fully
// and the output must lie inside the support of one of the two.
void ExpectRulePeaksInOutputTerm(const std::string& file) {
  FuzzySystem system = FuzzySystem::Load(ShippedFis(file));
  const fl::Engine& engine = system.engine();
  const fl::RuleBlock& block = *engine.getRuleBlock(0);
  ASSERT_EQ(block.numberOfRules(), system.rule_count());

  struct Parsed {
    std::vector<const fl::Term*> antecedent;  // per input, null if unused
    const fl::Term* consequent;
  };
  std::vector<Parsed> rules;
  for (std::size_t r = 0; r < block.numberOfRules(); ++r) {
    Parsed p{std::vector<const fl::Term*>(system.input_count(), nullptr), nullptr};
    std::vector<const fl::Expression*> stack{block.getRule(r)->getAntecedent()->getExpression()};
    while (!stack.empty()) {
      const fl::Expression* e = stack.back();
      stack.pop_back();
      if (e->type() == fl::Expression::Operator) {
        stack.push_back(static_cast<const fl::Operator*>(e)->left);
        stack.push_back(static_cast<const fl::Operator*>(e)->right);
        continue;
      }
      const auto* prop = static_cast<const fl::Proposition*>(e);
      for (std::size_t i = 0; i < system.input_count(); ++i) {
        if (prop->variable == engine.getInputVariable(i)) p.antecedent[i] = prop->term;
      }
    }
    p.consequent = block.getRule(r)->getConsequent()->conclusions().at(0)->term;
    rules.push_back(p);
  }

  std::size_t checked = 0;
  for (std::size_t r = 0; r < rules.size(); ++r) {
    std::vector<const fl::Term*> allowed{rules[r].consequent};
    for (std::size_t o = 0; o < rules.size(); ++o) {
      if (o != r && rules[o].antecedent == rules[r].antecedent) {
        allowed.push_back(rules[o].consequent);
      }
    }
    // Every combination of peaks: the rule's own term where it names one, all terms otherwise.
    std::vector<std::vector<double>> choices;
    for (std::size_t i = 0; i < system.input_count(); ++i) {
      std::vector<double> peaks;
      if (rules[r].antecedent[i] != nullptr) {
        peaks.push_back(Peak(*rules[r].antecedent[i]));
        EXPECT_DOUBLE_EQ(rules[r].antecedent[i]->membership(peaks.back()), 1.0);
      } else {
        for (const fl::Term* t : engine.getInputVariable(i)->terms()) peaks.push_back(Peak(*t));
      }
      choices.push_back(peaks);
    }
    ASSERT_EQ(choices.size(), 3u);
    for (double x : choices[0]) {
      for (double y : choices[1]) {
        for (double z : choices[2]) {
          const std::array<double, 3> in{x, y, z};
          const double out = system.Evaluate(in);
          bool inside = false;
          for (const fl::Term* t : allowed) inside = inside || t->membership(out) > 0.0;
          EXPECT_TRUE(inside) << file << " rule " << r + 1 << " at (" << x << ", " << y << ", " << z
                              << ") gives " << out << ", outside term "
                              << rules[r].consequent->getName();
          ++checked;
        }
      }
    }
  }
  EXPECT_GE(checked, rules.size());
}

TEST(FuzzySystemEvaluate, RewardRulePeaksGiveTheRulesOutputTerm) {
  ExpectRulePeaksInOutputTerm("reward.fis");
}

TEST(FuzzySystemEvaluate, ExpertiseRulePeaksGiveTheRulesOutputTerm) {
  ExpectRulePeaksInOutputTerm("expertise.fis");
}

double PeakOf(const FuzzySystem& system, std::size_t input, const std::string& term) {
  return Peak(*system.engine().getInputVariable(input)->getTerm(term));
}

// Table 3.1 has no rule for delta_distance VB with angle FL or FR: the documented default
// (README: -0.5, the D centroid) comes out, at every distance.
TEST(FuzzySystemEvaluate, RewardEmptyCellsGiveTheDocumentedDefault) {
  const FuzzySystem reward = FuzzySystem::Load(ShippedFis("reward.fis"));
  EXPECT_EQ(reward.output_default(), -0.5);
  for (const char* angle : {"FL", "FR"}) {
    for (const char* distance : {"CL", "NM", "VF"}) {
      const std::array<double, 3> in{PeakOf(reward, 0, "VB"), PeakOf(reward, 1, angle),
                                     PeakOf(reward, 2, distance)};
      EXPECT_EQ(reward.Evaluate(in), reward.output_default()) << angle << " " << distance;
    }
  }
  // The same cell at the very range end (delta -10, angle 0 / 360).
  EXPECT_EQ(reward.Evaluate(std::array<double, 3>{-10, 0, 2000}), -0.5);
  EXPECT_EQ(reward.Evaluate(std::array<double, 3>{-10, 360, 50}), -0.5);
}

// Table 3.2 leaves (avg NM, pos GD), (avg BD, pos GD) and (avg NM, pos BD, abs GD) uncovered:
// the documented default score (README: 0.5) comes out.
TEST(FuzzySystemEvaluate, ExpertiseUncoveredCombinationsGiveTheDocumentedDefault) {
  const FuzzySystem expertise = FuzzySystem::Load(ShippedFis("expertise.fis"));
  EXPECT_EQ(expertise.output_default(), 0.5);
  for (const char* abs : {"BD", "NM", "GD"}) {
    for (const char* avg : {"NM", "BD"}) {
      const std::array<double, 3> in{PeakOf(expertise, 0, avg), PeakOf(expertise, 1, "GD"),
                                     PeakOf(expertise, 2, abs)};
      EXPECT_EQ(expertise.Evaluate(in), 0.5) << avg << " GD " << abs;
    }
  }
  const std::array<double, 3> in{PeakOf(expertise, 0, "NM"), PeakOf(expertise, 1, "BD"),
                                 PeakOf(expertise, 2, "GD")};
  EXPECT_EQ(expertise.Evaluate(in), 0.5);
  // A learner that only ever earned 0 (proximity-gated credit, never near the insect).
  EXPECT_EQ(expertise.Evaluate(std::array<double, 3>{0.0, 1.0, 0.0}), 0.5);
}

TEST(FuzzySystemEvaluate, NonFiniteInputIsRejectedNamingTheInput) {
  const FuzzySystem reward = FuzzySystem::Load(ShippedFis("reward.fis"));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  try {
    reward.Evaluate(std::array<double, 3>{1.0, nan, 100.0});
    ADD_FAILURE() << "NaN accepted";
  } catch (const FuzzyError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'angle'"));
    EXPECT_THAT(e.what(), HasSubstr("NaN"));
    EXPECT_THAT(e.what(), HasSubstr("reward.fis"));
  }
  try {
    reward.Evaluate(std::array<double, 3>{1.0, 10.0, -inf});
    ADD_FAILURE() << "-inf accepted";
  } catch (const FuzzyError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'distance'"));
    EXPECT_THAT(e.what(), HasSubstr("infinite"));
  }
  try {
    reward.Evaluate(std::array<double, 2>{1.0, 10.0});
    ADD_FAILURE() << "two inputs accepted";
  } catch (const FuzzyError& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected 3 inputs"));
  }
}

TEST(FuzzySystemEvaluate, OutOfRangeInputsAreClampedToTheRange) {
  const FuzzySystem reward = FuzzySystem::Load(ShippedFis("reward.fis"));
  EXPECT_EQ(reward.Evaluate(std::array<double, 3>{25.0, 90.0, 5000.0}),
            reward.Evaluate(std::array<double, 3>{10.0, 90.0, 3000.0}));
  EXPECT_EQ(reward.Evaluate(std::array<double, 3>{-3.0, -45.0, -1.0}),
            reward.Evaluate(std::array<double, 3>{-3.0, 0.0, 0.0}));
}

TEST(FuzzySystemCopy, CopiesAreIndependentEngines) {
  FuzzySystem a = FuzzySystem::Load(ShippedFis("reward.fis"));
  FuzzySystem b = a;
  b.SetResolution(10000);
  EXPECT_EQ(a.resolution(), 100);
  EXPECT_EQ(b.resolution(), 10000);
  EXPECT_NE(&a.engine(), &b.engine());
  const std::array<double, 3> in{2.2, 75.0, 640.0};
  EXPECT_NEAR(a.Evaluate(in), b.Evaluate(in), 1e-2);
  FuzzySystem c = FuzzySystem::Load(ShippedFis("expertise.fis"));
  c = b;
  EXPECT_EQ(c.rule_count(), 69u);
  EXPECT_EQ(c.Evaluate(in), b.Evaluate(in));
  FuzzySystem d = std::move(c);
  EXPECT_EQ(d.Evaluate(in), b.Evaluate(in));
  EXPECT_THROW(a.SetResolution(0), FuzzyError);
}

TEST(FuzzySystemLoad, UnknownTermInARuleNamesTheLine) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  // Rule 1 (VB RR VF -> E) with angle term 9, which does not exist.
  const std::string bad = Replace(text, "\n1 3 3, 5 (1) : 1", "\n1 9 3, 5 (1) : 1");
  std::size_t line = 1;
  for (std::size_t i = 0; i < bad.find("\n1 9 3, 5") + 1; ++i) line += bad[i] == '\n';
  TempFis fis("unknown_term", bad);
  const std::string error = ErrorOf(fis.path());
  EXPECT_THAT(error, HasSubstr(fis.path().string() + ":" + std::to_string(line) + ":"));
  EXPECT_THAT(error, HasSubstr("angle"));
}

TEST(FuzzySystemLoad, MissingRulesSectionIsRejected) {
  const std::string text = ReadText(ShippedFis("expertise.fis"));
  TempFis fis("no_rules", text.substr(0, text.find("\n[Rules]")));
  EXPECT_THAT(ErrorOf(fis.path()), HasSubstr("no rules"));
}

TEST(FuzzySystemLoad, GarbageAndMissingFilesAreRejected) {
  TempFis garbage("garbage", "this is not a fuzzy system\n\x01\x02\xff\n[[[\n");
  EXPECT_THAT(ErrorOf(garbage.path()), HasSubstr(garbage.path().string() + ":1:"));
  TempFis empty("empty", "");
  EXPECT_THAT(ErrorOf(empty.path()), HasSubstr("[Output]"));
  EXPECT_THAT(ErrorOf("/nonexistent/brids/none.fis"), HasSubstr("cannot open"));
}

TEST(FuzzySystemLoad, MissingOrNonFiniteDefaultIsRejected) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  TempFis no_default("no_default", Replace(text, "Default=-0.5\n", ""));
  EXPECT_THAT(ErrorOf(no_default.path()), HasSubstr("Default="));
  TempFis nan_default("nan_default", Replace(text, "Default=-0.5", "Default=nan"));
  EXPECT_THAT(ErrorOf(nan_default.path()), HasSubstr("Default="));
}

TEST(FuzzySystemLoad, BadRangesAndTermsAreRejectedNamingThem) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  TempFis inverted("inverted", Replace(text, "Range=[0 3000]", "Range=[3000 0]"));
  EXPECT_THAT(ErrorOf(inverted.path()), HasSubstr("'distance'"));
  TempFis short_mf("short_mf", Replace(text, "'trimf',[-6 -3 0]", "'trimf',[-6 -3]"));
  EXPECT_THAT(ErrorOf(short_mf.path()), HasSubstr(short_mf.path().string() + ":"));
  // fuzzylite's importer does not accept a trailing '%' comment after a membership function.
  TempFis percent("percent", Replace(text, "'trimf',[-6 -3 0]", "'trimf',[-6 -3 0] % bad"));
  EXPECT_THAT(ErrorOf(percent.path()), HasSubstr(percent.path().string() + ":"));
}

// The 1-based line of 'text' on which 'needle' (which must occur) starts.
std::size_t LineOf(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + at, '\n'));
}

// "<path>:<line>:" for the line of 'needle', plus the 1-based column of 'needle' + 'skip'.
std::string At(const TempFis& fis, const std::string& text, const std::string& needle,
               std::size_t skip) {
  const auto at = text.find(needle);
  const auto line_start = text.rfind('\n', at) + 1;  // npos + 1 = 0 on the first line
  return fis.path().string() + ":" + std::to_string(LineOf(text, needle)) + ":" +
         std::to_string(at - line_start + skip + 1) + ": ";
}

// fuzzylite reads whatever rules the file holds: a lost rule (68 of 69) changed every result.
TEST(FuzzySystemCounts, OneRuleDeletedIsRefusedAtTheNumRulesLine) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  const auto rule = text.find("\n3 1 1, ");  // one rule line, its comment included
  const std::string bad = Replace(text, text.substr(rule, text.find('\n', rule + 1) - rule), "");
  TempFis fis("one_rule_deleted", bad);
  EXPECT_EQ(ErrorOf(fis.path()), At(fis, bad, "NumRules=69", 9) +
                                     "[System] NumRules=69 but the [Rules] section holds 68 rules");
}

TEST(FuzzySystemCounts, TruncatedFileIsRefusedAtTheNumRulesLine) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  // Cut after the 15th rule line: a partial download or a copy that stopped.
  std::size_t at = text.find("\n[Rules]");
  for (int rule = 0; rule < 15;) {
    at = text.find('\n', at + 1);
    const std::string next = text.substr(at + 1, 1);
    if (!next.empty() && std::isdigit(static_cast<unsigned char>(next[0])) != 0) ++rule;
  }
  const std::string bad = text.substr(0, text.find('\n', at + 1) + 1);
  TempFis fis("truncated", bad);
  EXPECT_EQ(ErrorOf(fis.path()), At(fis, bad, "NumRules=69", 9) +
                                     "[System] NumRules=69 but the [Rules] section holds 15 rules");
  // The expertise file cut before its rules.
  const std::string expertise = ReadText(ShippedFis("expertise.fis"));
  const std::string no_rules = expertise.substr(0, expertise.find("\n[Rules]") + 1);
  TempFis cut("no_rules_section", no_rules);
  EXPECT_EQ(ErrorOf(cut.path()),
            At(cut, no_rules, "NumRules=15", 9) +
                "[System] NumRules=15 but the file holds no rules (no [Rules] section)");
}

TEST(FuzzySystemCounts, WrongNumInputsNumOutputsOrNumMFsIsRefusedAtItsValue) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  const std::string inputs = Replace(text, "NumInputs=3", "NumInputs=4");
  TempFis a("num_inputs", inputs);
  EXPECT_EQ(ErrorOf(a.path()), At(a, inputs, "NumInputs=4", 10) +
                                   "[System] NumInputs=4 but the file holds 3 [Input<k>] sections");
  const std::string outputs = Replace(text, "NumOutputs=1", "NumOutputs=2");
  TempFis b("num_outputs", outputs);
  EXPECT_EQ(ErrorOf(b.path()),
            At(b, outputs, "NumOutputs=2", 11) +
                "[System] NumOutputs=2 but the file holds 1 [Output<k>] sections");
  // delta_distance declares 6 terms and holds 5 (one lost, or a sixth never written).
  const std::string mfs = Replace(text, "NumMFs=5", "NumMFs=6");
  TempFis c("num_mfs", mfs);
  EXPECT_EQ(ErrorOf(c.path()),
            At(c, mfs, "NumMFs=6", 7) + "[Input1] NumMFs=6 but the section holds 5 MF<k>= terms");
  const std::string count = Replace(text, "NumRules=69", "NumRules=sixty-nine");
  TempFis d("not_a_count", count);
  EXPECT_EQ(ErrorOf(d.path()), At(d, count, "NumRules=", 9) +
                                   "[System] NumRules=sixty-nine is not a count (a non-negative "
                                   "integer)");
  const std::string missing = Replace(text, "NumRules=69\n", "");
  TempFis e("no_num_rules", missing);
  EXPECT_EQ(ErrorOf(e.path()), e.path().string() + ":" +
                                   std::to_string(LineOf(missing, "[System]")) +
                                   ": [System] has no NumRules= (the file must state how many it "
                                   "holds)");
}

// A control byte in a name: fuzzylite drops it silently; the error names it escaped, not raw.
TEST(FuzzySystemCounts, ControlByteInsideANameIsRefusedEscapedAtItsColumn) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  const std::string bad = Replace(text, "Name='distance'",
                                  "Name='dist\x07"
                                  "ance'");
  TempFis fis("control_byte", bad);
  const std::string error = ErrorOf(fis.path());
  EXPECT_EQ(error,
            At(fis, bad, "Name='dist", 10) + "a control byte \\x07 in the file (a .fis is text)");
  EXPECT_EQ(error.find('\x07'), std::string::npos);
  // Other characters fuzzylite would drop from a name: the column of the first.
  const std::string spaced = Replace(text, "MF2='BD':", "MF2='B D':");
  TempFis space("space_in_term", spaced);
  EXPECT_EQ(ErrorOf(space.path()),
            At(space, spaced, "MF2='B D'", 6) +
                "term name 'B D' holds a character fuzzylite drops from names ( ): a name is "
                "letters, digits, '_' and '.'");
}

// Random byte edits of the shipped file either load or give a FuzzyError; never a crash.
TEST(FuzzySystemLoad, CorruptedFilesGiveErrorsNotCrashes) {
  const std::string text = ReadText(ShippedFis("expertise.fis"));
  RandomStream rng(7, "fuzzy_corrupt");
  const std::string alphabet = "[]=,:;()'%#/ -.0123456789eEinfa\n\t";
  int rejected = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::string bad = text;
    const int edits = 1 + static_cast<int>(rng.Index(4));
    for (int e = 0; e < edits; ++e) {
      // Edit the part after the comment header, where the content is.
      const std::size_t start = text.find("[System]");
      const std::size_t at = start + rng.Index(static_cast<std::uint32_t>(bad.size() - start));
      bad[at] = alphabet[rng.Index(static_cast<std::uint32_t>(alphabet.size()))];
    }
    TempFis fis("corrupt", bad);
    try {
      const FuzzySystem system = FuzzySystem::Load(fis.path());
      const double out = system.Evaluate(std::array<double, 3>{0.1, 0.6, 0.3});
      EXPECT_TRUE(std::isfinite(out));
    } catch (const FuzzyError& e) {
      EXPECT_THAT(e.what(), HasSubstr(fis.path().string()));
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 0);
}

// A user edits a rule in a copy of the file and reloads: no recompiling, a different answer.
TEST(FuzzySystemLoad, EditedRuleChangesTheAnswerAfterReload) {
  const std::string text = ReadText(ShippedFis("reward.fis"));
  const FuzzySystem original = FuzzySystem::Load(ShippedFis("reward.fis"));
  // Rule 69: VG and FR and CL -> A; the edit makes it E.
  TempFis edited("edited", Replace(text, "\n5 5 1, 1 (1) : 1", "\n5 5 1, 5 (1) : 1"));
  const FuzzySystem changed = FuzzySystem::Load(edited.path());
  EXPECT_EQ(changed.rule_count(), 69u);
  const std::array<double, 3> in{PeakOf(original, 0, "VG"), PeakOf(original, 1, "FR"),
                                 PeakOf(original, 2, "CL")};
  const fl::OutputVariable& out = *original.engine().getOutputVariable(0);
  EXPECT_GT(out.getTerm("A")->membership(original.Evaluate(in)), 0.0);
  EXPECT_GT(out.getTerm("E")->membership(changed.Evaluate(in)), 0.0);
}

}  // namespace
}  // namespace brids::fuzzy
