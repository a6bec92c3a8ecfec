#include "agents/fuzzy/compiled_fis.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace brids::fuzzy {
namespace {

[[noreturn]] void Unsupported(const FuzzySystem& system, const std::string& what) {
  throw FuzzyError(system.file().string() + ": cannot compile exactly: " + what);
}

// Collects the propositions of a flat "p1 and p2 and ..." / "p1 or p2 or ..." tree. 'op' is the
// connective seen so far (empty before the first operator).
void Flatten(const FuzzySystem& system, const fl::Expression* node, std::string& op,
             std::vector<const fl::Proposition*>& out, const std::string& rule_text) {
  if (node == nullptr) Unsupported(system, "empty antecedent in rule: " + rule_text);
  if (node->type() == fl::Expression::Proposition) {
    out.push_back(static_cast<const fl::Proposition*>(node));
    return;
  }
  const auto* oper = static_cast<const fl::Operator*>(node);
  if (!op.empty() && op != oper->name) {
    Unsupported(system, "rule mixes 'and' and 'or': " + rule_text);
  }
  op = oper->name;
  Flatten(system, oper->left, op, out, rule_text);
  Flatten(system, oper->right, op, out, rule_text);
}

// Sorts the 'n' values at 'v' ascending (n is tiny here).
void InsertionSort(double* v, std::size_t n) {
  for (std::size_t i = 1; i < n; ++i) {
    const double x = v[i];
    std::size_t j = i;
    for (; j > 0 && v[j - 1] > x; --j) v[j] = v[j - 1];
    v[j] = x;
  }
}

// One output term's membership on a segment (a line), clipped at the term's degree.
struct Line {
  double slope, inv_slope, intercept, clip;
  double At(double x) const { return std::max(0.0, std::min(clip, slope * x + intercept)); }
  // Where the line meets its clip level, if strictly inside (x0, x1); else NaN.
  double ClipPoint(double x0, double x1) const {
    if (slope == 0.0) return NAN;
    const double xc = (clip - intercept) * inv_slope;
    return xc > x0 && xc < x1 ? xc : NAN;
  }
};

// Adds the linear piece from (xa, ya) to (xb, yb): twice its area and six times its moment.
inline void AddPiece(double xa, double ya, double xb, double yb, double& area2, double& moment6) {
  const double dx = xb - xa;
  area2 += dx * (ya + yb);
  moment6 += dx * (xa * (2.0 * ya + yb) + xb * (ya + 2.0 * yb));
}

// The general envelope code of CompiledFis::Centroid for one or two lines on [x0, x1], written
// out: the same sub-breakpoints, pieces and operations in the same order, so the result is
// bit-identical, without its arrays, loops and sorts.
inline void EnvelopeOfOne(double x0, double x1, const Line& a, double& area2, double& moment6) {
  const double xc = a.ClipPoint(x0, x1);
  double v0 = a.At(x0);
  if (!std::isnan(xc)) {
    const double vc = a.At(xc);
    if (xc > x0) AddPiece(x0, v0, xc, vc, area2, moment6);
    x0 = xc;
    v0 = vc;
  }
  if (x1 > x0) AddPiece(x0, v0, x1, a.At(x1), area2, moment6);
}

inline void EnvelopeOfTwo(double x0, double x1, const Line& a, const Line& b, double& area2,
                          double& moment6) {
  std::array<double, 4> px{x0, 0.0, 0.0, 0.0};
  std::size_t np = 1;
  const double ca = a.ClipPoint(x0, x1);
  if (!std::isnan(ca)) px[np++] = ca;
  const double cb = b.ClipPoint(x0, x1);
  if (!std::isnan(cb)) px[np++] = cb;
  if (np == 3 && px[1] > px[2]) std::swap(px[1], px[2]);
  px[np++] = x1;
  double a0 = a.At(x0);
  double b0 = b.At(x0);
  for (std::size_t p = 1; p < np; ++p) {
    const double xa = px[p - 1];
    const double xb = px[p];
    const double a1 = a.At(xb);
    const double b1 = b.At(xb);
    if (xb > xa) {
      const double d0 = a0 - b0;
      const double d1 = a1 - b1;
      const double ya = std::max(a0, b0);
      const double yb = std::max(a1, b1);
      if ((d0 > 0.0 && d1 < 0.0) || (d0 < 0.0 && d1 > 0.0)) {
        const double t = d0 / (d0 - d1);
        const double xm = xa + t * (xb - xa);
        const double ym = a0 + t * (a1 - a0);
        AddPiece(xa, ya, xm, ym, area2, moment6);
        AddPiece(xm, ym, xb, yb, area2, moment6);
      } else {
        AddPiece(xa, ya, xb, yb, area2, moment6);
      }
    }
    a0 = a1;
    b0 = b1;
  }
}

// Two doubles processed together (SSE2 packed; a plain pair elsewhere), for the lean path.
#if defined(__SSE2__)
struct Pair {
  __m128d v;
};
inline Pair Load2(const double* p) { return {_mm_loadu_pd(p)}; }
// The two halves loaded one by one: each is forwarded from the scalar store that wrote it (a
// 16-byte load over two 8-byte stores would wait for them to reach the cache).
inline Pair LoadHalves(const double* p) { return {_mm_loadh_pd(_mm_load_sd(p), p + 1)}; }
inline void Store2(double* p, Pair a) { _mm_storeu_pd(p, a.v); }
inline Pair Both(double x) { return {_mm_set1_pd(x)}; }
inline Pair Lanes(double lo, double hi) { return {_mm_set_pd(hi, lo)}; }
inline Pair operator+(Pair a, Pair b) { return {_mm_add_pd(a.v, b.v)}; }
inline Pair operator-(Pair a, Pair b) { return {_mm_sub_pd(a.v, b.v)}; }
inline Pair operator*(Pair a, Pair b) { return {_mm_mul_pd(a.v, b.v)}; }
inline Pair Min(Pair a, Pair b) { return {_mm_min_pd(a.v, b.v)}; }
inline Pair Max(Pair a, Pair b) { return {_mm_max_pd(a.v, b.v)}; }
// Per lane: a if a >= t, else 0.
inline Pair KeepIfAtLeast(Pair a, Pair t) { return {_mm_and_pd(_mm_cmpge_pd(a.v, t.v), a.v)}; }
// {a.hi, b.lo}.
inline Pair Shift(Pair a, Pair b) { return {_mm_shuffle_pd(a.v, b.v, 1)}; }
inline double Sum(Pair a) { return _mm_cvtsd_f64(_mm_add_sd(a.v, _mm_unpackhi_pd(a.v, a.v))); }
#else
struct Pair {
  double lo, hi;
};
inline Pair Load2(const double* p) { return {p[0], p[1]}; }
inline Pair LoadHalves(const double* p) { return {p[0], p[1]}; }
inline void Store2(double* p, Pair a) {
  p[0] = a.lo;
  p[1] = a.hi;
}
inline Pair Both(double x) { return {x, x}; }
inline Pair Lanes(double lo, double hi) { return {lo, hi}; }
inline Pair operator+(Pair a, Pair b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline Pair operator-(Pair a, Pair b) { return {a.lo - b.lo, a.hi - b.hi}; }
inline Pair operator*(Pair a, Pair b) { return {a.lo * b.lo, a.hi * b.hi}; }
inline Pair Min(Pair a, Pair b) { return {a.lo < b.lo ? a.lo : b.lo, a.hi < b.hi ? a.hi : b.hi}; }
inline Pair Max(Pair a, Pair b) { return {a.lo > b.lo ? a.lo : b.lo, a.hi > b.hi ? a.hi : b.hi}; }
inline Pair KeepIfAtLeast(Pair a, Pair t) {
  return {a.lo >= t.lo ? a.lo : 0.0, a.hi >= t.hi ? a.hi : 0.0};
}
inline Pair Shift(Pair a, Pair b) { return {a.hi, b.lo}; }
inline double Sum(Pair a) { return a.lo + a.hi; }
#endif

#if defined(__SSE2__)
// 'yes' ? a : b without a branch.
inline double Select(bool yes, double a, double b) {
  const __m128d mask = _mm_castsi128_pd(_mm_set1_epi64x(-static_cast<std::int64_t>(yes)));
  return _mm_cvtsd_f64(
      _mm_or_pd(_mm_and_pd(mask, _mm_set_sd(a)), _mm_andnot_pd(mask, _mm_set_sd(b))));
}
#else
inline double Select(bool yes, double a, double b) { return yes ? a : b; }
#endif

// One lean-path rule entry (see CompiledFis::fast_entries_): degree[e[3]] = max(degree[e[3]],
// min of the three slots). Written as compares so that it compiles to minsd / maxsd.
inline void ApplyEntry(const double* slots, double* degree, const std::uint8_t* e) {
  const double a = slots[e[0]];
  const double b = slots[e[1]];
  const double c = slots[e[2]];
  double d = b < a ? b : a;
  d = c < d ? c : d;
  double& g = degree[e[3]];
  g = d > g ? d : g;
}

// The line (x - x0) * slope + offset that 'shape' (a, b, c, d, height) is on the segment
// [x0, x1] of its input when no vertex lies strictly inside it.
template <typename Shape>
void LineOn(const Shape& s, double x0, double x1, double& slope, double& offset) {
  const double mid = 0.5 * (x0 + x1);
  slope = 0.0;
  offset = 0.0;
  if (mid <= s.a || mid >= s.d) return;
  if (mid < s.b) {
    slope = s.height / (s.b - s.a);
    offset = s.height * (x0 - s.a) / (s.b - s.a);
  } else if (mid <= s.c) {
    offset = s.height;
  } else {
    slope = -s.height / (s.d - s.c);
    offset = s.height * (s.d - x0) / (s.d - s.c);
  }
}

}  // namespace

double CompiledFis::Shape::Membership(double x) const {
  if (x < a || x > d) return 0.0;
  if (x < b) return height * std::min(1.0, (x - a) / (b - a));
  if (x <= c) return height;
  if (x < d) return height * (d - x) / (d - c);
  return 0.0;
}

CompiledFis::FastShape::FastShape(const Shape& s)
    : a(s.a),
      rise_scale(s.b > s.a ? 1.0 / (s.b - s.a) : 1e300),
      rise_offset(s.b > s.a ? 0.0 : 1.0),
      d(s.d),
      fall_scale(s.d > s.c ? 1.0 / (s.d - s.c) : 1e300),
      fall_offset(s.d > s.c ? 0.0 : 1.0),
      height(s.height) {}

CompiledFis CompiledFis::Compile(const FuzzySystem& system, Path path) {
  const fl::Engine& engine = system.engine();
  CompiledFis out;
  out.file_ = system.file().string();
  out.fire_threshold_ = fl::fuzzylite::macheps();

  auto shape_of = [&](const fl::Term* term, const std::string& variable) -> Shape {
    Shape s{};
    if (const auto* tri = dynamic_cast<const fl::Triangle*>(term)) {
      s = {tri->getVertexA(), tri->getVertexB(), tri->getVertexB(), tri->getVertexC(),
           tri->getHeight()};
    } else if (const auto* trap = dynamic_cast<const fl::Trapezoid*>(term)) {
      s = {trap->getVertexA(), trap->getVertexB(), trap->getVertexC(), trap->getVertexD(),
           trap->getHeight()};
    } else {
      Unsupported(system, "term '" + term->getName() + "' of '" + variable + "' is a " +
                              term->className() + " (only Triangle and Trapezoid compile)");
    }
    if (!std::isfinite(s.a) || !std::isfinite(s.b) || !std::isfinite(s.c) || !std::isfinite(s.d) ||
        !std::isfinite(s.height) || s.height < 0 || !(s.a <= s.b && s.b <= s.c && s.c <= s.d)) {
      Unsupported(system, "term '" + term->getName() + "' of '" + variable +
                              "' needs finite, ordered vertices and height (" + term->parameters() +
                              ")");
    }
    return s;
  };

  std::map<const fl::Term*, std::uint32_t> input_term_index;
  std::map<const fl::Variable*, std::size_t> input_index;
  if (engine.numberOfInputVariables() > kMaxInputs) {
    Unsupported(system, "more than " + std::to_string(kMaxInputs) + " inputs");
  }
  for (std::size_t i = 0; i < engine.numberOfInputVariables(); ++i) {
    const fl::InputVariable& v = *engine.getInputVariable(i);
    if (!v.isEnabled()) Unsupported(system, "input '" + v.getName() + "' is disabled");
    Input input;
    input.name = v.getName();
    input.min = v.getMinimum();
    input.max = v.getMaximum();
    input.first_term = static_cast<std::uint32_t>(out.input_terms_.size());
    input.term_count = static_cast<std::uint32_t>(v.numberOfTerms());
    for (const fl::Term* term : v.terms()) {
      input_term_index[term] = static_cast<std::uint32_t>(out.input_terms_.size());
      out.input_terms_.push_back(shape_of(term, v.getName()));
    }
    input_index[&v] = i;
    out.inputs_.push_back(input);
    out.input_names_.push_back(v.getName());
  }
  if (out.input_terms_.size() > kMaxInputTerms) {
    Unsupported(system, "more than " + std::to_string(kMaxInputTerms) + " input terms");
  }

  const fl::OutputVariable& output = *engine.getOutputVariable(0);
  if (!output.isEnabled()) Unsupported(system, "output '" + output.getName() + "' is disabled");
  if (output.isLockPreviousValue()) {
    Unsupported(system, "output '" + output.getName() + "' locks its previous value (stateful)");
  }
  if (output.numberOfTerms() > kMaxOutputTerms) {
    Unsupported(system, "more than " + std::to_string(kMaxOutputTerms) + " output terms");
  }
  const fl::SNorm* aggregation = output.fuzzyOutput()->getAggregation();
  if (aggregation == nullptr || aggregation->className() != fl::Maximum().className()) {
    Unsupported(system, "aggregation of '" + output.getName() + "' is not Maximum (max)");
  }
  const fl::Defuzzifier* defuzzifier = output.getDefuzzifier();
  if (defuzzifier == nullptr || defuzzifier->className() != fl::Centroid().className()) {
    Unsupported(system, "defuzzifier of '" + output.getName() + "' is not Centroid");
  }
  std::map<const fl::Term*, std::uint32_t> output_term_index;
  for (const fl::Term* term : output.terms()) {
    output_term_index[term] = static_cast<std::uint32_t>(out.output_terms_.size());
    out.output_terms_.push_back(shape_of(term, output.getName()));
  }
  out.out_min_ = output.getMinimum();
  out.out_max_ = output.getMaximum();
  out.default_ = output.getDefaultValue();

  for (std::size_t b = 0; b < engine.numberOfRuleBlocks(); ++b) {
    const fl::RuleBlock& block = *engine.getRuleBlock(b);
    if (!block.isEnabled()) continue;
    const fl::TNorm* conjunction = block.getConjunction();
    const fl::SNorm* disjunction = block.getDisjunction();
    const fl::TNorm* implication = block.getImplication();
    const fl::Activation* activation = block.getActivation();
    if (implication == nullptr || implication->className() != fl::Minimum().className()) {
      Unsupported(system, "implication is not Minimum (min)");
    }
    if (activation != nullptr && activation->className() != fl::General().className()) {
      Unsupported(system, "rule activation " + activation->className() + " (only General)");
    }
    for (std::size_t r = 0; r < block.numberOfRules(); ++r) {
      const fl::Rule& rule = *block.getRule(r);
      if (!rule.isEnabled()) continue;
      const std::string& text = rule.getText();
      if (!rule.isLoaded()) Unsupported(system, "rule not loaded: " + text);
      std::vector<const fl::Proposition*> props;
      std::string op;
      Flatten(system, rule.getAntecedent()->getExpression(), op, props, text);
      const bool is_or = op == fl::Rule::orKeyword();
      if (!op.empty() && op != fl::Rule::andKeyword() && !is_or) {
        Unsupported(system, "operator '" + op + "' in rule: " + text);
      }
      if (props.size() > 1 && !is_or &&
          (conjunction == nullptr || conjunction->className() != fl::Minimum().className())) {
        Unsupported(system, "conjunction (AndMethod) is not Minimum (min)");
      }
      if (props.size() > 1 && is_or &&
          (disjunction == nullptr || disjunction->className() != fl::Maximum().className())) {
        Unsupported(system, "disjunction (OrMethod) is not Maximum (max)");
      }
      Rule compiled{static_cast<std::uint32_t>(out.propositions_.size()),
                    static_cast<std::uint32_t>(props.size()),
                    static_cast<std::uint32_t>(out.consequents_.size()),
                    0,
                    is_or,
                    rule.getWeight()};
      if (!std::isfinite(compiled.weight) || compiled.weight < 0) {
        Unsupported(system, "rule weight is not a finite non-negative number: " + text);
      }
      for (const fl::Proposition* p : props) {
        const auto var = input_index.find(p->variable);
        if (var == input_index.end()) {
          Unsupported(system, "antecedent on a non-input variable in rule: " + text);
        }
        bool negate = false;
        for (const fl::Hedge* hedge : p->hedges) {
          if (hedge->name() != fl::Not().name() || negate) {
            Unsupported(system, "hedge '" + hedge->name() + "' in rule: " + text);
          }
          negate = true;
        }
        const auto term = input_term_index.find(p->term);
        if (term == input_term_index.end()) Unsupported(system, "unknown term in rule: " + text);
        out.propositions_.push_back({term->second, negate});
      }
      for (const fl::Proposition* p : rule.getConsequent()->conclusions()) {
        if (p->variable != &output || !p->hedges.empty()) {
          Unsupported(system, "consequent must be '" + output.getName() +
                                  " is <term>' without hedges in rule: " + text);
        }
        const auto term = output_term_index.find(p->term);
        if (term == output_term_index.end()) Unsupported(system, "unknown term in rule: " + text);
        out.consequents_.push_back(term->second);
        ++compiled.consequent_count;
      }
      out.rules_.push_back(compiled);
    }
  }
  for (const Shape& shape : out.input_terms_) out.fast_input_terms_.emplace_back(shape);
  out.BuildSegments();
  out.BuildCells();
  if (path == Path::kFastest) out.BuildFast();
  return out;
}

double CompiledFis::Evaluate(std::span<const double> inputs) const {
  // x - x is 0 for a finite x and NaN for NaN or an infinity: one test for all inputs.
  if (fast_vectors_ != 0 && inputs.size() == 3) {
    const double* x = inputs.data();
    if ((x[0] - x[0]) + (x[1] - x[1]) + (x[2] - x[2]) == 0.0) {
      // Both shipped systems have the lean path's shape (see BuildFast).
      switch (fast_vectors_) {
        case 1:
          return EvaluateFast<1>(x);
        case 2:
          return EvaluateFast<2>(x);
        case 3:
          return EvaluateFast<3>(x);
        default:
          return EvaluateFast<4>(x);
      }
    }
  }
  double nan_if_bad = 0.0;
  for (const double x : inputs) nan_if_bad += x - x;
  if (inputs.size() != inputs_.size() || !(nan_if_bad == 0.0)) {
    detail::ThrowBadInputs(file_, input_names_, inputs);
  }
  // 3 inputs with at most 2 non-zero terms per segment: the loops over the inputs and their
  // terms are unrolled.
  if (inputs.size() == 3 && uniform_max_terms_ == 2) return EvaluateFixed<3, 2>(inputs.data());
  return EvaluateFixed<0, 0>(inputs.data());
}

template <std::size_t N, std::uint32_t M>
double CompiledFis::EvaluateFixed(const double* inputs) const {
  const std::size_t n = N == 0 ? inputs_.size() : N;
  // Sparse fuzzification: per input, its segment and the memberships of the segment's terms
  // in the input's slots (and in mu, for the general rules).
  std::array<double, kMaxInputTerms + 1> mu;  // + the zero term
  const bool general = !general_rules_.empty();
  if (general) std::fill_n(mu.begin(), input_terms_.size(), 0.0);
  std::array<double, kMaxSlots> slots;
  std::uint32_t cell = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Input& in = inputs_[i];
    const double x = detail::MinOf(detail::MaxOf(inputs[i], in.min), in.max);
    // The segment: the grid's guess, then across the breakpoints in between (at most one but
    // for rounding at a grid cell's edge).
    const double* guarded = in.guarded.data();
    const auto g = static_cast<std::uint32_t>((x - in.min) * in.grid_scale);
    std::uint32_t k = in.grid[std::min<std::size_t>(g, in.grid.size() - 1)];
    k += x >= guarded[k + 1] ? 1 : 0;
    while (x < guarded[k]) --k;
    while (x >= guarded[k + 1]) ++k;
    cell += k * in.cell_stride;
    double* slot = slots.data() + in.slot_base;
    const std::uint32_t max_terms = M == 0 ? in.max_terms : M;
    const std::uint32_t* term = in.segment_terms.data() + k * max_terms;
    for (std::uint32_t j = 0; j < max_terms; ++j) {
      const double m = fast_input_terms_[term[j]].Membership(x);
      if (general) mu[term[j]] = m;
      slot[j] = m;
    }
    slot[max_terms] = 1.0;
  }
  slots[zero_slot_] = 0.0;

  // Each output term's degree: the max over its rules' strengths. (fuzzylite triggers a rule
  // only if its strength is at least macheps: the max of the triggered ones is the max of
  // all, thresholded once below.)
  const std::size_t terms = output_terms_.size();
  std::array<double, kMaxOutputTerms> degree{};
  auto activate = [&](std::uint32_t term, double d) {
    degree[term] = detail::MaxOf(degree[term], d);
  };
  const CellEntry* entry = cell_entries_.data() + std::size_t{cell} * cell_size_;
  const std::uint8_t* slot = cell_slots_.data() + std::size_t{cell} * cell_size_ * n;
  if (unit_weights_) {
    for (std::uint32_t e = 0; e < cell_size_; ++e, ++entry, slot += n) {
      double d = slots[slot[0]];
      for (std::size_t i = 1; i < n; ++i) d = detail::MinOf(d, slots[slot[i]]);
      activate(entry->term, d);
    }
  } else {
    for (std::uint32_t e = 0; e < cell_size_; ++e, ++entry, slot += n) {
      double d = slots[slot[0]];
      for (std::size_t i = 1; i < n; ++i) d = detail::MinOf(d, slots[slot[i]]);
      activate(entry->term, d * weights_[entry->weight]);
    }
  }
  for (const std::uint32_t index : general_rules_) {
    const Rule& rule = rules_[index];
    const Proposition* p = propositions_.data() + rule.first_proposition;
    const Proposition* prop_end = p + rule.proposition_count;
    double d = rule.disjunction ? 0.0 : 1.0;
    for (; p != prop_end; ++p) {
      const double m = p->negate ? 1.0 - mu[p->term] : mu[p->term];
      d = rule.disjunction ? std::max(d, m) : std::min(d, m);
    }
    for (std::uint32_t c = 0; c < rule.consequent_count; ++c) {
      activate(consequents_[rule.first_consequent + c], d * rule.weight);
    }
  }

  // The exact centroid over [out_min_, out_max_] of F(x) = max_j min(degree_j, term_j(x)).
  // The pair segments in closed form (the polynomials are summed in BuildSegments).
  const double threshold = fire_threshold_;
  double area = 0.0;
  double moment = 0.0;
  std::array<double, kMaxOutputTerms> clipped;
  const TermPolynomial* t = term_polynomials_.data();
  for (std::size_t j = 0; j < terms; ++j, ++t) {
    degree[j] = detail::KeepIfAtLeast(degree[j], threshold);
    const double d = detail::MinOf(degree[j], 1.0);
    clipped[j] = d;
    area += d * (t->area1 + d * t->area2);
    moment += d * (t->moment1 + d * (t->moment2 + d * t->moment3));
  }
  for (const PairOverlap& o : pair_overlaps_) {
    const double m = detail::MinOf(detail::MinOf(clipped[o.falling], clipped[o.rising]), 0.5);
    const double overlap = m - m * m;
    area -= o.area * overlap;
    moment -= o.moment * overlap;
  }
  if (!general_segments_.empty()) {
    AddGeneralSegments(std::span<const double>(degree.data(), terms), area, moment);
  }
  // No rule fired: all degrees are 0, and so is the area.
  if (!(area > 0.0)) return default_;
  const double result = moment / area;
  if (!std::isfinite(result)) return default_;
  return std::clamp(result, out_min_, out_max_);
}

template <std::size_t V>
double CompiledFis::EvaluateFast(const double* inputs) const {
  // Per input: its segment from the grid, the memberships of the segment's two terms in slots
  // 4i, 4i + 1, then "any" (1) and zero; and the cell's offset into fast_entries_.
  alignas(16) std::array<double, 12> slots;
  alignas(16) std::array<double, kFastTerms + 2> degree;  // chain positions, then 2 dummies
  for (std::size_t v = 0; v < degree.size(); v += 2) Store2(degree.data() + v, Both(0.0));
  const FastSegment* segments = fast_segments_.data();
  const FastGridCell* grid = fast_grid_.data();
  auto fuzzify = [&](std::size_t i) {
    const FastInput& in = fast_inputs_[i];
    double x = inputs[i];
    x = x > in.min ? x : in.min;
    x = x < in.max ? x : in.max;
    const auto g = static_cast<std::uint32_t>((x - in.min) * in.grid_scale);
    const FastGridCell& cell = grid[in.grid_first + (g < in.grid_last ? g : in.grid_last)];
    const FastSegment& s = segments[cell.segment + (x >= cell.split ? 1u : 0u)];
    const Pair line = Both(x - s.x0) * Load2(s.slope) + Load2(s.offset);
    Store2(slots.data() + 4 * i, Min(Max(line, Both(0.0)), Load2(s.height)));
    Store2(slots.data() + 4 * i + 2, Lanes(1.0, 0.0));
    return s.cell_offset;
  };
  const std::uint32_t offset = fuzzify(0) + fuzzify(1) + fuzzify(2);

  // The cell's rules: each output term's degree is the max of its rules' strengths. Entries
  // come in pairs; a long cell's tail is behind one (mostly predicted) branch.
  const std::uint8_t* const block = fast_entries_.data() + offset;
  const std::uint8_t* e = block + 4;
  for (const std::uint8_t* end = e + fast_short_bytes_; e != end; e += 8) {
    ApplyEntry(slots.data(), degree.data(), e);
    ApplyEntry(slots.data(), degree.data(), e + 4);
  }
  if (block[0] != 0) {
    for (const std::uint8_t* end = block + 4 + fast_entry_bytes_; e != end; e += 8) {
      ApplyEntry(slots.data(), degree.data(), e);
      ApplyEntry(slots.data(), degree.data(), e + 4);
    }
  }

  // The centroid in closed form (as in EvaluateFixed) over the cell's window of chain
  // positions, two at a time; the overlap of position p is with p + 1 (0 at the window's
  // ends: the degrees outside it are 0). Unrolled (a fold over v), so all stays in registers.
  const FastCentroid& c = fast_centroid_;
  const std::size_t w = block[1];
  const Pair threshold = Both(fire_threshold_);
  std::array<Pair, V + 1> d;
  std::array<Pair, V> area;
  std::array<Pair, V> moment;
  [&]<std::size_t... v>(std::index_sequence<v...>) {
    ((d[v] = Min(KeepIfAtLeast(LoadHalves(degree.data() + 2 * v), threshold), Both(1.0))), ...);
    d[V] = Both(0.0);
    auto pair = [&](std::size_t u) {
      const std::size_t p = w + 2 * u;
      const Pair m = Min(Min(d[u], Shift(d[u], d[u + 1])), Both(0.5));
      const Pair overlap = m - m * m;
      area[u] = d[u] * (Load2(&c.area1[p]) + d[u] * Load2(&c.area2[p])) -
                Load2(&c.overlap_area[p]) * overlap;
      moment[u] = d[u] * (Load2(&c.moment1[p]) +
                          d[u] * (Load2(&c.moment2[p]) + d[u] * Load2(&c.moment3[p]))) -
                  Load2(&c.overlap_moment[p]) * overlap;
    };
    (pair(v), ...);
  }
  (std::make_index_sequence<V>{});
  for (std::size_t v = 1; v < V; ++v) {
    area[0] = area[0] + area[v];
    moment[0] = moment[0] + moment[v];
  }
  // No rule fired: all degrees are 0, and so is the area; then (or if the quotient is not
  // finite) the default, selected without a branch.
  const double total_area = Sum(area[0]);
  const bool fired = total_area > 0.0;
  double result = Sum(moment[0]) / (fired ? total_area : 1.0);
  const bool finite = fired && std::abs(result) <= std::numeric_limits<double>::max();
  result = result > out_min_ ? result : out_min_;
  result = result < out_max_ ? result : out_max_;
  return Select(finite, result, default_);
}

void CompiledFis::BuildFast() {
  fast_vectors_ = 0;
  const std::size_t terms = output_terms_.size();
  if (inputs_.size() != 3 || !general_rules_.empty() || !general_segments_.empty() ||
      !unit_weights_ || cell_size_ == 0 || terms == 0 || terms > kFastTerms) {
    return;
  }
  // The output terms as chains: every pair segment must join neighbours (falling, rising).
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  std::vector<std::uint32_t> next(terms, kNone);
  std::vector<std::uint32_t> prev(terms, kNone);
  for (const PairOverlap& o : pair_overlaps_) {
    if (o.falling == o.rising || (next[o.falling] != kNone && next[o.falling] != o.rising) ||
        (prev[o.rising] != kNone && prev[o.rising] != o.falling)) {
      return;
    }
    next[o.falling] = o.rising;
    prev[o.rising] = o.falling;
  }
  std::vector<std::uint32_t> position(terms, kNone);
  std::uint32_t placed = 0;
  for (std::uint32_t j = 0; j < terms; ++j) {
    if (prev[j] != kNone) continue;
    for (std::uint32_t t = j; t != kNone; t = next[t]) position[t] = placed++;
  }
  if (placed != terms) return;  // a cycle
  FastCentroid centroid;
  for (std::uint32_t j = 0; j < terms; ++j) {
    const TermPolynomial& t = term_polynomials_[j];
    const std::uint32_t p = position[j];
    centroid.area1[p] = t.area1;
    centroid.area2[p] = t.area2;
    centroid.moment1[p] = t.moment1;
    centroid.moment2[p] = t.moment2;
    centroid.moment3[p] = t.moment3;
  }
  for (const PairOverlap& o : pair_overlaps_) {
    centroid.overlap_area[position[o.falling]] += o.area;
    centroid.overlap_moment[position[o.falling]] += o.moment;
  }

  // Inputs: at most one breakpoint per grid cell, and each segment's terms lines there.
  const std::uint32_t entries = cell_size_ + (cell_size_ & 1u);
  const std::uint32_t block_bytes = 4 + 4 * entries;
  const auto zero_term = static_cast<std::uint32_t>(input_terms_.size());
  std::array<FastInput, 3> fast_inputs{};
  std::vector<FastSegment> segments;
  std::vector<FastGridCell> grid;
  for (std::size_t i = 0; i < 3; ++i) {
    const Input& in = inputs_[i];
    if (in.max_terms > 2) return;
    FastInput& fi = fast_inputs[i];
    fi.min = in.min;
    fi.max = in.max;
    fi.grid_scale = in.grid_scale;
    fi.grid_first = static_cast<std::uint32_t>(grid.size());
    fi.grid_last = static_cast<std::uint32_t>(in.grid.size() - 1);
    const auto segment_first = static_cast<std::uint32_t>(segments.size());
    // The grid cell of x, computed exactly as EvaluateFast does.
    auto cell_of = [&fi](double x) {
      const auto g = static_cast<std::uint32_t>((x - fi.min) * fi.grid_scale);
      return g < fi.grid_last ? g : fi.grid_last;
    };
    const std::size_t first_cell = grid.size();
    grid.resize(first_cell + fi.grid_last + 1,
                {std::numeric_limits<double>::infinity(), segment_first});
    // Breakpoint b (interior, index k + 1) starts segment k + 1: cells after b's get at least
    // k + 1; b's own cell splits at b (at most one breakpoint per cell, else no lean path).
    for (std::size_t k = 0; k + 2 < in.breaks.size(); ++k) {
      const double b = in.breaks[k + 1];
      FastGridCell& own = grid[first_cell + cell_of(b)];
      if (own.split != std::numeric_limits<double>::infinity()) return;
      own.split = b;
      own.segment = segment_first + static_cast<std::uint32_t>(k);
      for (std::size_t g = cell_of(b) + 1; g <= fi.grid_last; ++g) {
        grid[first_cell + g].segment = segment_first + static_cast<std::uint32_t>(k + 1);
      }
    }
    const std::size_t count = in.breaks.size() - 1;
    for (std::size_t k = 0; k < count; ++k) {
      const double x0 = in.breaks[k];
      const double x1 = in.breaks[k + 1];
      FastSegment seg{};
      seg.x0 = x0;
      seg.cell_offset = static_cast<std::uint32_t>(k * in.cell_stride * block_bytes);
      for (std::uint32_t j = 0; j < in.max_terms; ++j) {
        const std::uint32_t t = in.segment_terms[k * in.max_terms + j];
        if (t == zero_term) continue;
        const Shape& shape = input_terms_[t];
        LineOn(shape, x0, x1, seg.slope[j], seg.offset[j]);
        seg.height[j] = shape.height;
        // The line must give the membership on all of [x0, x1) (and at x1 on the last
        // segment): not so for a vertical edge falling at x0, whose point x0 is on the plateau.
        for (const double x : {x0, 0.5 * (x0 + x1), k + 1 == count ? x1 : x0}) {
          const double line =
              std::min(std::max((x - x0) * seg.slope[j] + seg.offset[j], 0.0), shape.height);
          if (!(std::abs(line - shape.Membership(x)) <= 1e-12 * std::max(1.0, shape.height))) {
            return;
          }
        }
      }
      segments.push_back(seg);
    }
  }

  // How many entries every cell runs ('short', even): the fewest expected entries per
  // evaluation for inputs uniform over the ranges, a long cell costing its whole list plus a
  // mispredicted branch (counted as 6 entries). A cell's share of the input volume is the
  // product of its segments' shares.
  const std::size_t cells = cell_entries_.size() / cell_size_;
  std::vector<std::uint32_t> real(cells, 0);
  std::vector<double> share(cells, 1.0);
  for (std::size_t c = 0; c < cells; ++c) {
    for (std::uint32_t e = 0; e < cell_size_; ++e) {
      if (cell_slots_[(c * cell_size_ + e) * 3] != zero_slot_) ++real[c];
    }
    for (const Input& in : inputs_) {
      const std::size_t k = c / in.cell_stride % (in.breaks.size() - 1);
      share[c] *= (in.breaks[k + 1] - in.breaks[k]) / (in.max - in.min);
    }
  }
  // Each cell's window: from its lowest position, wide enough for every cell (in pairs).
  std::vector<std::uint32_t> window(cells, 0);
  std::uint32_t pairs = 1;
  for (std::size_t c = 0; c < cells; ++c) {
    std::uint32_t lo = kNone;
    std::uint32_t hi = 0;
    for (std::uint32_t e = 0; e < real[c]; ++e) {
      const std::uint32_t p = position[cell_entries_[c * cell_size_ + e].term];
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    if (lo == kNone) continue;
    window[c] = lo;
    pairs = std::max(pairs, (hi - lo + 2) / 2);
  }
  std::uint32_t short_entries = entries;
  double best = entries;
  for (std::uint32_t n = 0; n < entries; n += 2) {
    double cost = n;
    for (std::size_t c = 0; c < cells; ++c) {
      if (real[c] > n) cost += share[c] * (entries - n + 6.0);
    }
    if (cost < best) {
      best = cost;
      short_entries = n;
    }
  }

  // The cell blocks, with the lean slot numbering; padding entries on the zero slot, into the
  // two dummy degrees (not a chain of read-modify-writes on a real one).
  std::vector<std::uint8_t> bytes;
  bytes.reserve(cells * block_bytes);
  for (std::size_t c = 0; c < cells; ++c) {
    bytes.insert(bytes.end(), {real[c] > short_entries ? std::uint8_t{1} : std::uint8_t{0},
                               static_cast<std::uint8_t>(window[c]), 0, 0});
    for (std::uint32_t e = 0; e < entries; ++e) {
      const std::size_t index = c * cell_size_ + e;
      const bool padding = e >= cell_size_ || cell_slots_[index * 3] == zero_slot_;
      for (std::size_t i = 0; i < 3; ++i) {
        std::uint32_t slot = 3;  // zero
        if (!padding) {
          const Input& in = inputs_[i];
          const std::uint32_t local = cell_slots_[index * 3 + i] - in.slot_base;
          slot = static_cast<std::uint32_t>(4 * i) + (local < in.max_terms ? local : 2);
        }
        bytes.push_back(static_cast<std::uint8_t>(slot));
      }
      bytes.push_back(static_cast<std::uint8_t>(
          padding ? kFastTerms + e % 2 : position[cell_entries_[index].term] - window[c]));
    }
  }

  fast_inputs_ = fast_inputs;
  fast_segments_ = std::move(segments);
  fast_grid_ = std::move(grid);
  fast_entries_ = std::move(bytes);
  fast_entry_bytes_ = 4 * entries;
  fast_short_bytes_ = 4 * short_entries;
  fast_centroid_ = centroid;
  fast_vectors_ = pairs;
}

void CompiledFis::BuildCells() {
  const std::size_t n = inputs_.size();
  // The input of each global input term.
  std::vector<std::size_t> input_of(input_terms_.size());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t t = 0; t < inputs_[i].term_count; ++t) {
      input_of[inputs_[i].first_term + t] = i;
    }
  }
  // Per rule: the global term per input (-1: not used), or empty if it is a general rule.
  std::vector<std::vector<std::int64_t>> keys(rules_.size());
  for (std::size_t r = 0; r < rules_.size(); ++r) {
    const Rule& rule = rules_[r];
    bool cell = !rule.disjunction || rule.proposition_count <= 1;
    std::vector<std::int64_t> key(n, -1);
    for (std::uint32_t k = 0; cell && k < rule.proposition_count; ++k) {
      const Proposition& p = propositions_[rule.first_proposition + k];
      const std::size_t i = input_of[p.term];
      if (p.negate || key[i] != -1) cell = false;
      key[i] = p.term;
    }
    if (cell) keys[r] = key;
  }
  constexpr std::size_t kMaxCells = 1u << 16;
  std::size_t cells = 1;
  for (Input& in : inputs_) {
    in.cell_stride = static_cast<std::uint32_t>(cells);
    cells = std::min(cells * (in.breaks.size() - 1), kMaxCells + 1);
  }
  general_rules_.clear();
  cell_entries_.clear();
  cell_slots_.clear();
  weights_ = {0.0};  // the padding entries' (their degree is 0 anyway)
  if (cells > kMaxCells) {
    // Too many cells: every rule is general; one cell without entries.
    for (Input& in : inputs_) in.cell_stride = 0;
    for (std::size_t r = 0; r < rules_.size(); ++r) {
      general_rules_.push_back(static_cast<std::uint32_t>(r));
    }
    cell_size_ = 0;
    return;
  }
  for (std::size_t r = 0; r < rules_.size(); ++r) {
    if (keys[r].empty()) general_rules_.push_back(static_cast<std::uint32_t>(r));
  }
  std::vector<std::vector<CellEntry>> entries(cells);
  std::vector<std::vector<std::uint8_t>> slots(cells);
  std::vector<std::uint32_t> segment(n, 0);  // an odometer over the cells
  for (std::size_t c = 0; c < cells; ++c) {
    for (std::size_t r = 0; r < rules_.size(); ++r) {
      if (keys[r].empty()) continue;
      std::vector<std::uint8_t> slot(n);
      bool candidate = true;
      for (std::size_t i = 0; candidate && i < n; ++i) {
        const Input& in = inputs_[i];
        if (keys[r][i] < 0) {
          slot[i] = static_cast<std::uint8_t>(in.slot_base + in.max_terms);
          continue;
        }
        candidate = false;
        for (std::uint32_t j = 0; j < in.max_terms; ++j) {
          if (in.segment_terms[segment[i] * in.max_terms + j] == keys[r][i]) {
            slot[i] = static_cast<std::uint8_t>(in.slot_base + j);
            candidate = true;
          }
        }
      }
      if (!candidate) continue;
      const Rule& rule = rules_[r];
      const auto weight = std::find(weights_.begin(), weights_.end(), rule.weight);
      const auto w = static_cast<std::uint32_t>(weight - weights_.begin());
      if (weight == weights_.end()) weights_.push_back(rule.weight);
      for (std::uint32_t k = 0; k < rule.consequent_count; ++k) {
        entries[c].push_back({consequents_[rule.first_consequent + k], w});
        slots[c].insert(slots[c].end(), slot.begin(), slot.end());
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (++segment[i] + 1 < inputs_[i].breaks.size()) break;
      segment[i] = 0;
    }
  }
  // Every cell padded to the same number of entries (the loop's trip count is then the same
  // for every input), with entries on the zero slot.
  unit_weights_ =
      std::all_of(weights_.begin() + 1, weights_.end(), [](double w) { return w == 1.0; });
  cell_size_ = 0;
  for (const auto& e : entries)
    cell_size_ = std::max(cell_size_, static_cast<std::uint32_t>(e.size()));
  for (std::size_t c = 0; c < cells; ++c) {
    entries[c].resize(cell_size_, CellEntry{0, 0});
    slots[c].resize(std::size_t{cell_size_} * n, static_cast<std::uint8_t>(zero_slot_));
    cell_entries_.insert(cell_entries_.end(), entries[c].begin(), entries[c].end());
    cell_slots_.insert(cell_slots_.end(), slots[c].begin(), slots[c].end());
  }
}

void CompiledFis::BuildSegments() {
  static_assert(kMaxSlots <= 256, "slots are indexed by a byte");
  // The zero term (membership 0 everywhere) pads the segments' term lists.
  const auto zero_term = static_cast<std::uint32_t>(input_terms_.size());
  fast_input_terms_.emplace_back(Shape{0, 0, 0, 0, 0});
  std::uint32_t slot_count = 0;
  for (Input& in : inputs_) {
    in.breaks = {in.min, in.max};
    for (std::uint32_t t = in.first_term; t < in.first_term + in.term_count; ++t) {
      const Shape& s = input_terms_[t];
      for (double x : {s.a, s.b, s.c, s.d}) {
        if (x > in.min && x < in.max) in.breaks.push_back(x);
      }
    }
    std::sort(in.breaks.begin(), in.breaks.end());
    in.breaks.erase(std::unique(in.breaks.begin(), in.breaks.end()), in.breaks.end());
    in.segment_first = {0};
    const std::size_t segments = in.breaks.size() - 1;
    for (std::size_t k = 0; k < segments; ++k) {
      // No vertex lies inside the segment, so a term is non-zero somewhere on it iff it is
      // non-zero at its middle or at its ends (a vertical edge at a breakpoint).
      const double x0 = in.breaks[k];
      const double x1 = in.breaks[k + 1];
      for (std::uint32_t t = in.first_term; t < in.first_term + in.term_count; ++t) {
        const Shape& s = input_terms_[t];
        if (s.Membership(0.5 * (x0 + x1)) > 0.0 || s.Membership(x0) > 0.0 ||
            (k + 1 == segments && s.Membership(x1) > 0.0)) {
          in.segment_terms.push_back(t);
        }
      }
      in.segment_first.push_back(static_cast<std::uint32_t>(in.segment_terms.size()));
    }
    // Every segment's list padded to the same length with the zero term (a fixed trip count).
    in.max_terms = 0;
    for (std::size_t k = 0; k < segments; ++k) {
      in.max_terms = std::max(in.max_terms, in.segment_first[k + 1] - in.segment_first[k]);
    }
    std::vector<std::uint32_t> padded;
    for (std::size_t k = 0; k < segments; ++k) {
      padded.insert(padded.end(), in.segment_terms.begin() + in.segment_first[k],
                    in.segment_terms.begin() + in.segment_first[k + 1]);
      padded.resize((k + 1) * in.max_terms, zero_term);
    }
    in.segment_terms = std::move(padded);
    in.slot_base = slot_count;
    slot_count += in.max_terms + 1;
    uniform_max_terms_ =
        &in == &inputs_.front() || uniform_max_terms_ == in.max_terms ? in.max_terms : 0;
    in.guarded = in.breaks;
    in.guarded.front() = -std::numeric_limits<double>::infinity();
    in.guarded.back() = std::numeric_limits<double>::infinity();
    // A grid of cells at most a quarter of the narrowest segment (at most 4096 cells).
    double narrowest = in.max - in.min;
    for (std::size_t k = 0; k < segments; ++k) {
      narrowest = std::min(narrowest, in.breaks[k + 1] - in.breaks[k]);
    }
    std::size_t cells = 1;
    while (cells < 4096 && (in.max - in.min) / static_cast<double>(cells) > 0.25 * narrowest) {
      cells *= 2;
    }
    in.grid_scale = static_cast<double>(cells) / (in.max - in.min);
    in.grid.resize(cells);
    for (std::size_t g = 0; g < cells; ++g) {
      const double left = in.min + static_cast<double>(g) / in.grid_scale;
      std::uint16_t k = 0;
      while (k + 1u < segments && in.breaks[k + 1u] <= left) ++k;
      in.grid[g] = k;
    }
  }
  zero_slot_ = slot_count;
  segment_x_ = {out_min_, out_max_};
  for (const Shape& t : output_terms_) {
    for (double x : {t.a, t.b, t.c, t.d}) {
      if (x > out_min_ && x < out_max_) segment_x_.push_back(x);
    }
  }
  std::sort(segment_x_.begin(), segment_x_.end());
  segment_x_.erase(std::unique(segment_x_.begin(), segment_x_.end()), segment_x_.end());
  segment_first_ = {0};
  term_polynomials_.assign(output_terms_.size(), TermPolynomial{});
  for (std::size_t k = 0; k + 1 < segment_x_.size(); ++k) {
    const double x0 = segment_x_[k];
    const double x1 = segment_x_[k + 1];
    const double dx = x1 - x0;
    // No vertex lies strictly inside the segment, so each membership is linear there; two
    // interior samples give its line exactly.
    const double xa = x0 + 0.25 * dx;
    const double xb = x0 + 0.75 * dx;
    std::vector<std::uint32_t> on;
    for (std::uint32_t j = 0; j < output_terms_.size(); ++j) {
      const double ya = output_terms_[j].Membership(xa);
      const double yb = output_terms_[j].Membership(xb);
      if (ya <= 0.0 && yb <= 0.0) continue;
      const double slope = (yb - ya) / (xb - xa);
      segment_terms_.push_back({j, slope, slope != 0.0 ? 1.0 / slope : 0.0, ya - slope * xa});
      on.push_back(j);
    }
    segment_first_.push_back(static_cast<std::uint32_t>(segment_terms_.size()));
    // The closed form needs exactly: falling = [.. x0 x0 x1] (c == x0, d == x1) and
    // rising = [x0 x1 ..] (a == x0, b == x1), both of height 1.
    auto falls = [&](const Shape& s) { return s.c == x0 && s.d == x1 && s.height == 1.0; };
    auto rises = [&](const Shape& s) { return s.a == x0 && s.b == x1 && s.height == 1.0; };
    if (on.size() == 2 && falls(output_terms_[on[1]]) && rises(output_terms_[on[0]])) {
      std::swap(on[0], on[1]);
    }
    if (on.size() == 2 && falls(output_terms_[on[0]]) && rises(output_terms_[on[1]])) {
      // In t = (x - x0) / w the clipped terms are A = min(p, 1 - t) and B = min(q, t), and
      // the envelope max(A, B) = A + B - min(A, B) with min(A, B) = min(m, t, 1 - t),
      // m = min(p, q, 1/2). Over t in [0, 1]: the areas are p - p^2/2, q - q^2/2 and m - m^2;
      // the moments about t = 0 are p/2 - p^2/2 + p^3/6, q/2 - q^3/6 and (m - m^2)/2. In x:
      // area w * a(t), moment w * (x0 * a(t) + w * moment(t)).
      const double w = dx;
      TermPolynomial& fall = term_polynomials_[on[0]];
      fall.area1 += w;
      fall.area2 -= 0.5 * w;
      fall.moment1 += w * x0 + 0.5 * w * w;
      fall.moment2 -= 0.5 * w * x0 + 0.5 * w * w;
      fall.moment3 += w * w / 6.0;
      TermPolynomial& rise = term_polynomials_[on[1]];
      rise.area1 += w;
      rise.area2 -= 0.5 * w;
      rise.moment1 += w * x0 + 0.5 * w * w;
      rise.moment2 -= 0.5 * w * x0;
      rise.moment3 -= w * w / 6.0;
      pair_overlaps_.push_back({on[0], on[1], w, w * x0 + 0.5 * w * w});
    } else if (!on.empty()) {
      general_segments_.push_back(static_cast<std::uint32_t>(k));
    }
  }
}

// The output segments that are not pair segments: the max-union of the clipped terms,
// integrated piecewise linearly between the segment ends, clip points and pairwise crossings.
void CompiledFis::AddGeneralSegments(std::span<const double> degrees, double& area,
                                     double& moment) const {
  std::array<Line, kMaxOutputTerms> lines;
  std::array<double, kMaxOutputTerms + 2> px;
  std::array<double, kMaxOutputTerms> v0;
  std::array<double, kMaxOutputTerms> v1;
  std::array<double, kMaxOutputTerms*(kMaxOutputTerms - 1) / 2 + 2> ts;
  double area2 = 0.0;    // twice the area
  double moment6 = 0.0;  // six times the first moment
  auto piece = [&](double xa, double ya, double xb, double yb) {
    AddPiece(xa, ya, xb, yb, area2, moment6);
  };

  for (const std::uint32_t k : general_segments_) {
    std::size_t n = 0;
    for (std::uint32_t e = segment_first_[k]; e < segment_first_[k + 1]; ++e) {
      const SegmentTerm& st = segment_terms_[e];
      if (degrees[st.term] > 0.0)
        lines[n++] = {st.slope, st.inv_slope, st.intercept, degrees[st.term]};
    }
    if (n == 0) continue;
    if (n <= 2) {
      // The common case (output terms overlapping pairwise), without the general machinery:
      // the same breakpoints and pieces as below.
      if (n == 1) {
        EnvelopeOfOne(segment_x_[k], segment_x_[k + 1], lines[0], area2, moment6);
      } else {
        EnvelopeOfTwo(segment_x_[k], segment_x_[k + 1], lines[0], lines[1], area2, moment6);
      }
      continue;
    }
    const double x0 = segment_x_[k];
    const double x1 = segment_x_[k + 1];
    // Sub-breakpoints: where a line meets its clip level.
    std::size_t np = 0;
    px[np++] = x0;
    for (std::size_t i = 0; i < n; ++i) {
      if (lines[i].slope != 0.0) {
        const double xc = (lines[i].clip - lines[i].intercept) * lines[i].inv_slope;
        if (xc > x0 && xc < x1) px[np++] = xc;
      }
    }
    px[np++] = x1;
    InsertionSort(px.data() + 1, np - 2);

    for (std::size_t i = 0; i < n; ++i) v0[i] = lines[i].At(x0);
    for (std::size_t p = 1; p < np; ++p) {
      const double xa = px[p - 1];
      const double xb = px[p];
      for (std::size_t i = 0; i < n; ++i) v1[i] = lines[i].At(xb);
      if (xb > xa) {
        if (n == 1) {
          piece(xa, v0[0], xb, v1[0]);
        } else if (n == 2) {
          const double d0 = v0[0] - v0[1];
          const double d1 = v1[0] - v1[1];
          const double ya = std::max(v0[0], v0[1]);
          const double yb = std::max(v1[0], v1[1]);
          if ((d0 > 0.0 && d1 < 0.0) || (d0 < 0.0 && d1 > 0.0)) {
            const double t = d0 / (d0 - d1);
            const double xm = xa + t * (xb - xa);
            const double ym = v0[0] + t * (v1[0] - v0[0]);
            piece(xa, ya, xm, ym);
            piece(xm, ym, xb, yb);
          } else {
            piece(xa, ya, xb, yb);
          }
        } else {
          // Each clipped term is linear on [xa, xb]; the envelope changes line only where two
          // of them cross.
          std::size_t nt = 0;
          ts[nt++] = 0.0;
          for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
              const double d0 = v0[i] - v0[j];
              const double d1 = v1[i] - v1[j];
              if ((d0 > 0.0 && d1 < 0.0) || (d0 < 0.0 && d1 > 0.0)) ts[nt++] = d0 / (d0 - d1);
            }
          }
          ts[nt++] = 1.0;
          InsertionSort(ts.data() + 1, nt - 2);
          auto envelope = [&](double t) {
            double y = 0.0;
            for (std::size_t i = 0; i < n; ++i) y = std::max(y, v0[i] + t * (v1[i] - v0[i]));
            return y;
          };
          double ya = envelope(0.0);
          for (std::size_t m = 1; m < nt; ++m) {
            const double yb = envelope(ts[m]);
            piece(xa + ts[m - 1] * (xb - xa), ya, xa + ts[m] * (xb - xa), yb);
            ya = yb;
          }
        }
      }
      std::copy_n(v1.begin(), n, v0.begin());
    }
  }
  area += 0.5 * area2;
  moment += moment6 * (1.0 / 6.0);
}

}  // namespace brids::fuzzy
