#include "agents/fuzzy/compiled_fis.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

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

}  // namespace

double CompiledFis::Shape::Membership(double x) const {
  if (x < a || x > d) return 0.0;
  if (x < b) return height * std::min(1.0, (x - a) / (b - a));
  if (x <= c) return height;
  if (x < d) return height * (d - x) / (d - c);
  return 0.0;
}

CompiledFis CompiledFis::Compile(const FuzzySystem& system) {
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
    Input input{v.getName(), v.getMinimum(), v.getMaximum(),
                static_cast<std::uint32_t>(out.input_terms_.size()),
                static_cast<std::uint32_t>(v.numberOfTerms())};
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
  return out;
}

double CompiledFis::Evaluate(std::span<const double> inputs) const {
  bool bad = inputs.size() != inputs_.size();
  for (std::size_t i = 0; !bad && i < inputs.size(); ++i) bad = !std::isfinite(inputs[i]);
  if (bad) detail::ThrowBadInputs(file_, input_names_, inputs);

  std::array<double, kMaxInputTerms> mu;
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    const Input& in = inputs_[i];
    const double x = std::clamp(inputs[i], in.min, in.max);
    for (std::uint32_t t = in.first_term; t < in.first_term + in.term_count; ++t) {
      mu[t] = input_terms_[t].Membership(x);
    }
  }

  std::array<double, kMaxOutputTerms> degree{};
  bool fired = false;
  for (const Rule& rule : rules_) {
    const Proposition* p = propositions_.data() + rule.first_proposition;
    const Proposition* end = p + rule.proposition_count;
    double d = rule.disjunction ? 0.0 : 1.0;
    for (; p != end; ++p) {
      const double m = p->negate ? 1.0 - mu[p->term] : mu[p->term];
      d = rule.disjunction ? std::max(d, m) : std::min(d, m);
    }
    d *= rule.weight;
    // fuzzylite triggers a rule only if its degree is greater than 0 by more than macheps.
    if (!(d >= fire_threshold_)) continue;
    fired = true;
    for (std::uint32_t c = 0; c < rule.consequent_count; ++c) {
      double& slot = degree[consequents_[rule.first_consequent + c]];
      slot = std::max(slot, d);
    }
  }
  if (!fired) return default_;
  return Centroid(std::span<const double>(degree.data(), output_terms_.size()));
}

// Exact centroid over [out_min_, out_max_] of F(x) = max_j min(degree_j, term_j(x)).
double CompiledFis::Centroid(std::span<const double> degrees) const {
  // The fired terms, clipped.
  std::array<Shape, kMaxOutputTerms> terms;
  std::array<double, kMaxOutputTerms> clip;
  std::size_t n = 0;
  // Every kink of every clipped term, plus the range ends.
  std::array<double, 2 + 6 * kMaxOutputTerms> xs;
  std::size_t nx = 0;
  xs[nx++] = out_min_;
  xs[nx++] = out_max_;
  auto add_point = [&](double x) {
    if (x > out_min_ && x < out_max_) xs[nx++] = x;
  };
  for (std::size_t j = 0; j < degrees.size(); ++j) {
    if (degrees[j] <= 0.0) continue;
    const Shape& s = output_terms_[j];
    terms[n] = s;
    clip[n] = degrees[j];
    ++n;
    add_point(s.a);
    add_point(s.b);
    add_point(s.c);
    add_point(s.d);
    if (degrees[j] < s.height) {
      const double level = degrees[j] / s.height;
      if (s.b > s.a) add_point(s.a + level * (s.b - s.a));
      if (s.d > s.c) add_point(s.d - level * (s.d - s.c));
    }
  }
  std::sort(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(nx));

  auto value = [&](std::size_t j, double x) { return std::min(clip[j], terms[j].Membership(x)); };
  std::array<double, kMaxOutputTerms> v0;
  std::array<double, kMaxOutputTerms> v1;
  for (std::size_t j = 0; j < n; ++j) v0[j] = value(j, xs[0]);

  double area = 0.0;
  double moment = 0.0;
  // Adds the linear piece from (xa, ya) to (xb, yb).
  auto piece = [&](double xa, double ya, double xb, double yb) {
    const double dx = xb - xa;
    area += 0.5 * dx * (ya + yb);
    moment += dx * (xa * (2.0 * ya + yb) + xb * (ya + 2.0 * yb)) / 6.0;
  };
  // Upper envelope at fraction t of the current interval.
  auto envelope = [&](double t) {
    double y = 0.0;
    for (std::size_t j = 0; j < n; ++j) y = std::max(y, v0[j] + t * (v1[j] - v0[j]));
    return y;
  };
  std::array<double, kMaxOutputTerms*(kMaxOutputTerms - 1) / 2 + 2> ts;
  for (std::size_t k = 1; k < nx; ++k) {
    const double x0 = xs[k - 1];
    const double x1 = xs[k];
    bool any = false;
    for (std::size_t j = 0; j < n; ++j) {
      v1[j] = value(j, x1);
      any = any || v0[j] > 0.0 || v1[j] > 0.0;
    }
    if (x1 > x0 && any) {
      // Each clipped term is linear on [x0, x1]; the envelope changes line only where two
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
      std::sort(ts.begin() + 1, ts.begin() + static_cast<std::ptrdiff_t>(nt) - 1);
      double ta = 0.0;
      double ya = envelope(0.0);
      for (std::size_t m = 1; m < nt; ++m) {
        const double tb = ts[m];
        const double yb = envelope(tb);
        piece(x0 + ta * (x1 - x0), ya, x0 + tb * (x1 - x0), yb);
        ta = tb;
        ya = yb;
      }
    }
    v0 = v1;
  }
  if (!(area > 0.0)) return default_;
  const double result = moment / area;
  if (!std::isfinite(result)) return default_;
  return std::clamp(result, out_min_, out_max_);
}

}  // namespace brids::fuzzy
