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
//
// How it is fast (see agents/fuzzy/README.md): per input, a uniform grid finds the segment
// between term vertices that holds the value and only that segment's non-zero terms are
// evaluated; per input cell (one segment per input) a precomputed list holds the rules that
// can fire there; on output segments where two full-height terms form a partition of unity
// (both shipped systems everywhere) the centroid's area and moment are closed-form
// polynomials in the clip levels, summed per output term at compile time. Lists are padded to
// fixed lengths and min/max are branch-free, so the hot path has almost no data-dependent
// branches.
//
// Systems of the shipped shape (3 inputs, at most 2 non-zero terms per input segment and each
// of them one line there, every rule a plain "and" of weight 1, every output segment such a
// partition of unity, the output terms a chain of at most 8 where each pair segment joins
// neighbours) take a leaner path, EvaluateFast: per segment the two memberships are one line
// each (x - x0) * slope + offset, evaluated as a pair; the cell's rules index one small slot
// array; the centroid runs on the clip levels two at a time with the overlaps between chain
// neighbours. Same formulas, different rounding (within ~1e-15 of the general path).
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

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace brids::fuzzy {
namespace detail {

// min / max of two doubles without a branch (std::min / std::max on data-dependent values
// often compile to compare-and-jump, which mispredicts on random inputs). Same results as
// std::min / std::max for non-NaN operands.
template <bool kMax>
inline double Extreme(double a, double b) {
#if defined(__SSE2__)
  const __m128d x = _mm_set_sd(a);
  const __m128d y = _mm_set_sd(b);
  return _mm_cvtsd_f64(kMax ? _mm_max_sd(x, y) : _mm_min_sd(x, y));
#else
  return (kMax ? a < b : b < a) ? b : a;
#endif
}
inline double MinOf(double a, double b) { return Extreme<false>(a, b); }
inline double MaxOf(double a, double b) { return Extreme<true>(a, b); }

// 'd' if d >= threshold, else 0, without a branch.
inline double KeepIfAtLeast(double d, double threshold) {
#if defined(__SSE2__)
  const __m128d v = _mm_set_sd(d);
  return _mm_cvtsd_f64(_mm_and_pd(_mm_cmpge_sd(v, _mm_set_sd(threshold)), v));
#else
  return d >= threshold ? d : 0.0;
#endif
}

}  // namespace detail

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
  // kFastest takes the lean path (EvaluateFast) when the system has its shape, else the general
  // one; kGeneral always takes the general one (the tests compare the two).
  enum class Path { kFastest, kGeneral };
  static CompiledFis Compile(const FuzzySystem& system, Path path = Path::kFastest);

  // Whether Evaluate takes the lean path.
  bool fast_path() const { return fast_vectors_ != 0; }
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
      return height * detail::MaxOf(0.0, detail::MinOf(1.0, detail::MinOf(rise, fall)));
    }
  };
  struct Input {
    std::string name;
    double min, max;
    std::uint32_t first_term, term_count;
    // Sparse fuzzification: breakpoints (term vertices and range ends, sorted) and, for each
    // segment [breaks[k], breaks[k+1]) (the last one closed), the terms that are non-zero
    // somewhere on it (global input term indices), padded with the zero term to max_terms:
    // segment k's are segment_terms[k * max_terms, (k + 1) * max_terms). They fill the input's
    // slots slot_base .. slot_base + max_terms - 1; slot slot_base + max_terms holds 1
    // ("any": a rule that does not use this input).
    std::vector<double> breaks;
    std::vector<std::uint32_t> segment_first;  // before padding; size breaks.size()
    std::vector<std::uint32_t> segment_terms;
    std::uint32_t slot_base = 0;
    std::uint32_t max_terms = 0;    // most terms on one segment
    std::uint32_t cell_stride = 0;  // segment index stride in the cell index
    // Segment lookup: a uniform grid of 'grid.size()' cells over [min, max] gives the segment
    // of each grid cell's left end; then x is moved across the few breakpoints between (the
    // grid is fine enough that a grid cell holds at most one). 'guarded' is the interior
    // breakpoints between -inf and +inf: segment k is [guarded[k], guarded[k + 1]).
    std::vector<std::uint16_t> grid;
    double grid_scale = 0;
    std::vector<double> guarded;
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
  // Output segments [x0, x1] where exactly two terms are non-zero, both of height 1, one
  // falling from 1 to 0 and one rising from 0 to 1 (a partition of unity, as in both shipped
  // systems), are "pair segments": the centroid's area and moment on them have a closed form
  // in the two clip levels p, q (see Centroid).
  // Summed over the pair segments, output term j at degree d (clipped at 1) adds
  // d * (area1 + d * area2) to the area and d * (moment1 + d * (moment2 + d * moment3)) to
  // the moment; each pair segment then takes off the overlap of its two terms.
  struct TermPolynomial {
    double area1 = 0, area2 = 0, moment1 = 0, moment2 = 0, moment3 = 0;
  };
  struct PairOverlap {
    std::uint32_t falling, rising;
    double area, moment;  // per unit of m - m^2, m = min(p, q, 1/2)
  };
  // A candidate rule of one input cell (one segment per input): the output term and the rule
  // weight (index into weights_). One entry per consequent; its input slots are in
  // cell_slots_.
  struct CellEntry {
    std::uint32_t term;
    std::uint32_t weight;
  };
  // Slots: per input its segment's terms, then "any"; then the zero slot. A byte indexes them.
  static constexpr std::size_t kMaxSlots = kMaxInputTerms + kMaxInputs + 1;

  // The lean path's data. Per input segment [x0, next vertex), its (up to) two non-zero terms'
  // memberships are min(max((x - x0) * slope + offset, 0), height); a missing second term has
  // all three 0. cell_offset: this segment's share of its cell's block offset in fast_entries_.
  struct FastSegment {
    double slope[2], offset[2], height[2];
    double x0;
    std::uint32_t cell_offset;
  };
  // A cell of an input's uniform grid, g = min(trunc((x - min) * grid_scale), last): the
  // segment (index into fast_segments_) of the cell's smallest x, and the one breakpoint
  // inside the cell (+inf if none): x's segment is segment + (x >= split). Built with the same
  // arithmetic as the lookup, which is monotone in x, so it is exact, rounding included.
  struct FastGridCell {
    double split;
    std::uint32_t segment;
  };
  // An input: clamp range and its grid (in fast_grid_).
  struct FastInput {
    double min, max, grid_scale;
    std::uint32_t grid_first, grid_last;
  };
  // At most this many output terms on the lean path (the chain positions); the degree array
  // holds two more, dummies: the padding entries' targets.
  static constexpr std::size_t kFastTerms = 8;
  // The centroid coefficients by chain position: TermPolynomial's, and the overlap between
  // positions p and p + 1 (0 where they share no pair segment); zero beyond the last term, so
  // that a window of positions may start at any term.
  struct FastCentroid {
    alignas(16) std::array<double, 2 * kFastTerms> area1{}, area2{}, moment1{}, moment2{},
        moment3{}, overlap_area{}, overlap_moment{};
  };

  CompiledFis() = default;
  void BuildSegments();
  void BuildCells();
  // Fills the lean path's data if the system has its shape (else leaves fast_vectors_ 0).
  void BuildFast();
  // Adds the area and first moment of the general output segments (all but the pair ones).
  void AddGeneralSegments(std::span<const double> degrees, double& area, double& moment) const;
  // Evaluate on checked inputs, for N inputs with M = max_terms each (0: any number).
  template <std::size_t N, std::uint32_t M>
  double EvaluateFixed(const double* inputs) const;
  // The lean path on checked inputs, with V = fast_vectors_ pairs of chain positions a window.
  template <std::size_t V>
  [[gnu::always_inline]] inline double EvaluateFast(const double* inputs) const;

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
  // can be non-zero: an input value visits only its cell's few candidates. Every cell has
  // cell_size_ entries (padded with entries on the zero slot). The other rules (or all of
  // them, if the cells would be too many) are in general_rules_, evaluated one by one.
  std::vector<CellEntry> cell_entries_;   // cell c: [c * cell_size_, (c + 1) * cell_size_)
  std::vector<std::uint8_t> cell_slots_;  // entry e, input i: cell_slots_[e * inputs + i]
  std::vector<double> weights_;
  bool unit_weights_ = false;            // every entry's weight is 1
  std::uint32_t uniform_max_terms_ = 0;  // every input's max_terms, if they are all equal
  std::uint32_t cell_size_ = 0;
  std::uint32_t zero_slot_ = 0;
  std::vector<std::uint32_t> general_rules_;
  std::vector<Shape> output_terms_;
  std::vector<double> segment_x_;             // sorted breakpoints, out_min_ .. out_max_
  std::vector<std::uint32_t> segment_first_;  // segment k: segment_terms_[first[k], first[k+1])
  std::vector<SegmentTerm> segment_terms_;
  std::vector<TermPolynomial> term_polynomials_;  // one per output term
  std::vector<PairOverlap> pair_overlaps_;        // one per pair segment
  std::vector<std::uint32_t> general_segments_;   // the other segments, by index
  double out_min_ = 0, out_max_ = 0, default_ = 0;
  double fire_threshold_ = 0;
  // The lean path (BuildFast): used iff fast_vectors_ != 0. A cell's rules reach a window of
  // at most 2 * fast_vectors_ consecutive chain positions (1..4 pairs); the centroid is
  // computed on that window only (the other degrees are 0). Per cell a block in
  // fast_entries_: a 4-byte header (byte 0: 1 if the cell has more than fast_short_bytes_ / 4
  // entries; byte 1: the window's first position), then fast_entry_bytes_ bytes of entries,
  // each 4 bytes: the slot of each input (input i: 4i, 4i + 1 its segment's terms, 4i + 2
  // "any" = 1, 4i + 3 zero) and the degree index (a position in the window, or a dummy for
  // padding).
  // Every cell runs its first fast_short_bytes_; only long cells the rest (most cells hold few
  // rules: expertise 0-3 of at most 8).
  std::uint32_t fast_vectors_ = 0;
  std::uint32_t fast_entry_bytes_ = 0;
  std::uint32_t fast_short_bytes_ = 0;
  std::array<FastInput, 3> fast_inputs_{};
  std::vector<FastSegment> fast_segments_;
  std::vector<FastGridCell> fast_grid_;
  std::vector<std::uint8_t> fast_entries_;
  FastCentroid fast_centroid_;
};

}  // namespace brids::fuzzy
