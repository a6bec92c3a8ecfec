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

#include <algorithm>
#include <array>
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
  // The same membership without branches: height * clamp(min(rise, fall), 0, 1) with
  // rise = (x - a) * rise_scale + rise_offset and fall = (d - x) * fall_scale + fall_offset.
  // A vertical edge (a == b or c == d) uses a huge scale and offset 1, so the edge point itself
  // belongs to the plateau, as in fuzzylite.
  struct FastShape {
    double a, rise_scale, rise_offset, d, fall_scale, fall_offset, height;
    explicit FastShape(const Shape& s);
    double Membership(double x) const {
      const double rise = (x - a) * rise_scale + rise_offset;
      const double fall = (d - x) * fall_scale + fall_offset;
      return height * std::max(0.0, std::min(1.0, std::min(rise, fall)));
    }
  };
  struct Input {
    std::string name;
    double min, max;
    std::uint32_t first_term, term_count;
    // Sparse fuzzification: breakpoints (term vertices and range ends, sorted) and, for each
    // segment [breaks[k], breaks[k+1]) (the last one closed), the terms that are non-zero
    // somewhere on it (global input term indices). Segment k's terms fill the input's slots
    // slot_base .. slot_base + m - 1; slot slot_base + max_terms holds 1 ("any": a rule that
    // does not use this input).
    std::vector<double> breaks;
    std::vector<std::uint32_t> segment_first;  // size breaks.size()
    std::vector<std::uint32_t> segment_terms;
    std::uint32_t slot_base = 0;
    std::uint32_t max_terms = 0;    // most terms on one segment
    std::uint32_t cell_stride = 0;  // segment index stride in the cell index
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

  // One output term on one segment between consecutive output-term vertices, where its
  // membership is the line slope * x + intercept (> 0 inside the segment).
  struct SegmentTerm {
    std::uint32_t term;
    double slope, inv_slope, intercept;
  };
  // An output segment [x0, x0 + width] where exactly two terms are non-zero, both of height 1,
  // one falling from 1 to 0 and one rising from 0 to 1 (a partition of unity, as in both
  // shipped systems): the centroid's area and moment on it have a closed form in the two
  // clip levels.
  struct PairSegment {
    double x0, width;
    std::uint32_t falling, rising;
  };
  // A candidate rule of one input cell (one segment per input): the slot of each input's term
  // (or its "any" slot), the output term and the rule weight. One entry per consequent.
  struct CellEntry {
    std::array<std::uint8_t, kMaxInputs> slot;
    std::uint32_t term;
    double weight;
  };

  CompiledFis() = default;
  void BuildSegments();
  void BuildCells();
  double Centroid(std::span<const double> degrees) const;

  std::string file_;
  std::vector<Input> inputs_;
  std::vector<std::string> input_names_;
  std::vector<Shape> input_terms_;
  std::vector<FastShape> fast_input_terms_;
  std::vector<Proposition> propositions_;
  std::vector<std::uint32_t> consequents_;  // output term indices
  std::vector<Rule> rules_;
  // Rules that are a plain "and" of at most one non-negated term per input are listed, per
  // input cell (the product of one fuzzification segment per input), where all their terms
  // can be non-zero: an input value visits only its cell's few candidates. The other rules
  // (or all of them, if the cells would be too many) are in general_rules_, evaluated one by
  // one.
  std::vector<std::uint32_t> cell_first_;  // cell c: cell_entries_[first[c], first[c+1])
  std::vector<CellEntry> cell_entries_;
  std::vector<std::uint32_t> general_rules_;
  std::vector<Shape> output_terms_;
  std::vector<double> segment_x_;             // sorted breakpoints, out_min_ .. out_max_
  std::vector<std::uint32_t> segment_first_;  // segment k: segment_terms_[first[k], first[k+1])
  std::vector<SegmentTerm> segment_terms_;
  std::vector<PairSegment> pair_segments_;
  std::vector<std::uint32_t> general_segments_;  // the other segments, by index
  double out_min_ = 0, out_max_ = 0, default_ = 0;
  double fire_threshold_ = 0;
};

}  // namespace brids::fuzzy
