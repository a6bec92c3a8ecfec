// A loaded FuzzySystem compiled into an exact, allocation-free evaluator for the hot path
// (the reward of every agent step).
//
// What it computes is what fuzzylite computes, without sampling: rule strengths are exact
// min/max of the input terms' memberships (times the rule weight); a rule fires when its
// strength exceeds fuzzylite's machine epsilon (1e-6), as in fuzzylite; the output is the exact
// centroid of the max-union of the fired output terms, each clipped at its strength (Mamdani
// min implication), integrated piecewise linearly between all breakpoints (term vertices, clip
// points and pairwise crossings). fuzzylite's Centroid samples that same function at
// 'resolution' midpoints, so the two agree to O(1/resolution^2) (<= 1e-3 at resolution 10000,
// checked by the tests and the benchmark).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "agents/fuzzy/fuzzy_system.hpp"

namespace brids::fuzzy {

class CompiledFis {
 public:
  // Upper bounds of what can be compiled (they size the evaluator's stack buffers).
  static constexpr std::size_t kMaxInputs = 16;
  static constexpr std::size_t kMaxInputTerms = 128;  // over all inputs
  static constexpr std::size_t kMaxOutputTerms = 16;

  // Compiles 'system'. Throws FuzzyError("<path>: cannot compile ...") naming the variable,
  // term or rule when the system uses something that cannot be evaluated exactly here: terms
  // other than Triangle / Trapezoid (or with non-finite vertices), hedges other than "not" in
  // antecedents, any hedge in consequents, rules mixing "and" and "or", a conjunction other
  // than Minimum, disjunction other than Maximum, implication other than Minimum, aggregation
  // other than Maximum, a defuzzifier other than Centroid, activation other than General,
  // disabled variables, or more than the limits above.
  static CompiledFis Compile(const FuzzySystem& system);

  std::size_t input_count() const { return inputs_.size(); }
  double output_min() const { return out_min_; }
  double output_max() const { return out_max_; }
  double output_default() const { return default_; }

  // Same contract as FuzzySystem::Evaluate: throws FuzzyError naming the input if a value is
  // NaN or infinite or the count is wrong; clamps values to each input's range; returns a
  // finite value in [output_min, output_max], the default when no rule fires. Const,
  // thread-safe and allocation-free (except when it throws).
  double Evaluate(std::span<const double> inputs) const;

 private:
  // A triangle is a trapezoid with b == c. Membership = height * shape, exactly as fuzzylite's
  // Triangle / Trapezoid (up to fuzzylite's 1e-6 comparison tolerance at the vertices).
  struct Shape {
    double a, b, c, d, height;
    double Membership(double x) const;
  };
  struct Input {
    std::string name;
    double min, max;
    std::uint32_t first_term, term_count;
  };
  struct Proposition {
    std::uint32_t term;  // index into input_terms_
    bool negate;         // hedge "not"
  };
  struct Rule {
    std::uint32_t first_proposition, proposition_count;
    std::uint32_t first_consequent, consequent_count;
    bool disjunction;  // propositions joined by "or" (else "and")
    double weight;
  };

  CompiledFis() = default;
  double Centroid(std::span<const double> degrees) const;

  std::string file_;
  std::vector<Input> inputs_;
  std::vector<std::string> input_names_;
  std::vector<Shape> input_terms_;
  std::vector<Proposition> propositions_;
  std::vector<std::uint32_t> consequents_;  // output term indices
  std::vector<Rule> rules_;
  std::vector<Shape> output_terms_;
  double out_min_ = 0, out_max_ = 0, default_ = 0;
  double fire_threshold_ = 0;
};

}  // namespace brids::fuzzy
