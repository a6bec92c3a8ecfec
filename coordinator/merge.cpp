#include "coordinator/merge.hpp"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace brids::coordinator {
namespace {

using Values = agents::QTable::Values;

void CheckShapes(const std::vector<Contribution>& in) {
  if (in.empty()) throw std::invalid_argument("merge: no contributions");
  const auto rows = in.front().table->states();
  const auto cols = in.front().table->actions();
  for (const Contribution& c : in) {
    if (c.table->states() != rows || c.table->actions() != cols) {
      throw std::invalid_argument("merge: agent " + std::to_string(c.agent_id) + " has a " +
                                  std::to_string(c.table->states()) + "x" +
                                  std::to_string(c.table->actions()) + " Q-table, expected " +
                                  std::to_string(rows) + "x" + std::to_string(cols));
    }
    if (!std::isfinite(c.score)) {
      throw std::invalid_argument("merge: agent " + std::to_string(c.agent_id) +
                                  " has a non-finite expertise score");
    }
  }
}

std::vector<std::uint32_t> Ids(const std::vector<Contribution>& in) {
  std::vector<std::uint32_t> ids;
  for (const Contribution& c : in) ids.push_back(c.agent_id);
  return ids;
}

Values WeightedSum(const std::vector<Contribution>& in, const std::vector<double>& w) {
  Values out = Values::Zero(in.front().table->states(), in.front().table->actions());
  for (std::size_t j = 0; j < in.size(); ++j) {
    if (w[j] != 0.0) out += w[j] * in[j].table->values();
  }
  return out;
}

// Everyone receives the same table built with one weight vector.
std::vector<MergedTable> Shared(const std::vector<Contribution>& in, const std::vector<double>& w) {
  const Values merged = WeightedSum(in, w);
  std::vector<MergedTable> out;
  for (const Contribution& c : in) out.push_back({c.agent_id, merged, Ids(in), w});
  return out;
}

class NoSharing final : public MergeStrategy {
 public:
  std::string name() const override { return "none"; }
  std::vector<MergedTable> Merge(const std::vector<Contribution>& in) const override {
    CheckShapes(in);
    std::vector<MergedTable> out;
    for (const Contribution& c : in)
      out.push_back({c.agent_id, c.table->values(), {c.agent_id}, {1.0}});
    return out;
  }
};

class EqualSharing final : public MergeStrategy {
 public:
  std::string name() const override { return "equal"; }
  bool SameForAll() const override { return true; }
  std::vector<MergedTable> Merge(const std::vector<Contribution>& in) const override {
    CheckShapes(in);
    return Shared(in, std::vector<double>(in.size(), 1.0 / static_cast<double>(in.size())));
  }
};

class ScoreWeighted final : public MergeStrategy {
 public:
  std::string name() const override { return "score_weighted"; }
  bool SameForAll() const override { return true; }
  std::vector<MergedTable> Merge(const std::vector<Contribution>& in) const override {
    CheckShapes(in);
    double total = 0.0;
    for (const Contribution& c : in) total += std::max(0.0, c.score);
    std::vector<double> w;
    for (const Contribution& c : in) {
      // All scores zero: no one is more expert than anyone else -> equal weights.
      w.push_back(total > 0 ? std::max(0.0, c.score) / total
                            : 1.0 / static_cast<double>(in.size()));
    }
    return Shared(in, w);
  }
};

class WeightedStrategySharing final : public MergeStrategy {
 public:
  explicit WeightedStrategySharing(const config::Sharing& s) : cfg_(s) {}
  std::string name() const override { return "wss"; }
  std::vector<MergedTable> Merge(const std::vector<Contribution>& in) const override {
    CheckShapes(in);
    std::vector<double> e;
    for (const Contribution& c : in) {
      e.push_back(Expertness(cfg_.wss_expertness(), c, cfg_.certainty_temperature()));
    }
    std::vector<MergedTable> out;
    for (std::size_t i = 0; i < in.size(); ++i) {
      const std::vector<double> w = WssWeights(e, i, cfg_.wss_alpha());
      out.push_back({in[i].agent_id, WeightedSum(in, w), Ids(in), w});
    }
    return out;
  }

 private:
  config::Sharing cfg_;
};

class VisitWeighted final : public MergeStrategy {
 public:
  std::string name() const override { return "visit_weighted"; }
  bool SameForAll() const override { return true; }
  std::vector<MergedTable> Merge(const std::vector<Contribution>& in) const override {
    CheckShapes(in);
    const auto rows = in.front().table->states();
    const auto cols = in.front().table->actions();
    Values num = Values::Zero(rows, cols);
    Values den = Values::Zero(rows, cols);
    Values mean = Values::Zero(rows, cols);
    std::vector<double> share;
    double all = 0.0;
    for (const Contribution& c : in) {
      const Values n = c.table->visit_counts().cast<double>();
      num += n.cwiseProduct(c.table->values());
      den += n;
      mean += c.table->values() / static_cast<double>(in.size());
      share.push_back(n.sum());
      all += n.sum();
    }
    for (double& s : share) s = all > 0 ? s / all : 1.0 / static_cast<double>(in.size());
    const Values merged = (den.array() > 0).select(num.cwiseQuotient(den.cwiseMax(1.0)), mean);
    std::vector<MergedTable> out;
    for (const Contribution& c : in) out.push_back({c.agent_id, merged, Ids(in), share});
    return out;
  }
};

}  // namespace

MergedTable MergeWithPartials(const std::string& strategy, const std::vector<Contribution>& flat,
                              const std::vector<agents::PartialSum>& partials) {
  const auto kind = agents::PartialKindOf(strategy);
  if (!kind) throw std::invalid_argument("merge: strategy '" + strategy + "' has no partial sums");
  // Every flat table is a partial of one source; all of them in the order of their first source.
  std::vector<agents::PartialSum> all = partials;
  for (const Contribution& c : flat)
    all.push_back(agents::SumOf(*kind, 0, {{c.agent_id, c.table}}));
  if (all.empty()) throw std::invalid_argument("merge: no contributions");
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return a.source_ids.front() < b.source_ids.front();
  });
  const auto rows = all.front().values.rows();
  const auto cols = all.front().values.cols();
  std::vector<std::pair<std::uint32_t, double>> sources;  // id, total visits
  Values sum = Values::Zero(rows, cols), num, den;
  if (*kind == agents::PartialKind::kVisitWeighted) {
    num = Values::Zero(rows, cols);
    den = Values::Zero(rows, cols);
  }
  for (const agents::PartialSum& p : all) {
    const std::string who = "merge: partial sum of agent " + std::to_string(p.source_ids.front());
    if (p.kind != *kind) throw std::invalid_argument(who + ": another strategy's");
    if (p.values.rows() != rows || p.values.cols() != cols) {
      throw std::invalid_argument(who + ": a " + std::to_string(p.values.rows()) + "x" +
                                  std::to_string(p.values.cols()) + " table, expected " +
                                  std::to_string(rows) + "x" + std::to_string(cols));
    }
    for (std::size_t i = 0; i < p.source_ids.size(); ++i) {
      sources.emplace_back(p.source_ids[i], p.source_visits[i]);
    }
    sum += p.values;
    if (*kind == agents::PartialKind::kVisitWeighted) {
      num += p.visit_values;
      den += p.visits;
    }
  }
  std::sort(sources.begin(), sources.end());
  for (std::size_t i = 1; i < sources.size(); ++i) {
    if (sources[i].first == sources[i - 1].first) {
      throw std::invalid_argument("merge: agent " + std::to_string(sources[i].first) +
                                  " is in two partial sums");
    }
  }
  const auto n = static_cast<double>(sources.size());
  MergedTable out{0, {}, {}, {}};  // target 0: every source's (wire::kSharedMergeTarget)
  double visits = 0.0;             // in id order, as the per-table merge adds them
  for (const auto& [id, v] : sources) visits += v;
  for (const auto& [id, v] : sources) {
    out.source_ids.push_back(id);
    out.weights.push_back(*kind == agents::PartialKind::kEqual ? 1.0 / n
                          : visits > 0                         ? v / visits
                                                               : 1.0 / n);
  }
  if (*kind == agents::PartialKind::kEqual) {
    out.values = sum / n;
  } else {
    const Values mean = sum / n;
    out.values = (den.array() > 0).select(num.cwiseQuotient(den.cwiseMax(1.0)), mean);
  }
  return out;
}

const std::vector<std::string>& KnownStrategies() {
  static const std::vector<std::string> names{"none", "equal", "score_weighted", "wss",
                                              "visit_weighted"};
  return names;
}

std::unique_ptr<MergeStrategy> MakeMergeStrategy(const std::string& name,
                                                 const config::Sharing& sharing) {
  if (name == "none") return std::make_unique<NoSharing>();
  if (name == "equal") return std::make_unique<EqualSharing>();
  if (name == "score_weighted") return std::make_unique<ScoreWeighted>();
  if (name == "wss") return std::make_unique<WeightedStrategySharing>(sharing);
  if (name == "visit_weighted") return std::make_unique<VisitWeighted>();
  std::string known;
  for (const auto& k : KnownStrategies()) known += (known.empty() ? "" : ", ") + k;
  throw std::invalid_argument("unknown sharing strategy '" + name + "' (known: " + known + ")");
}

void KeepFreedHeap() { mallopt(M_TRIM_THRESHOLD, 256 << 20); }

double Expertness(config::Sharing::Expertness measure, const Contribution& c, double temperature) {
  switch (measure) {
    case config::Sharing::NORMAL:
      return c.stats.sum_reward;
    case config::Sharing::ABSOLUTE:
      return c.stats.sum_abs_reward;
    case config::Sharing::POSITIVE:
      return c.stats.sum_positive;
    case config::Sharing::NEGATIVE:
      return c.stats.sum_negative;
    case config::Sharing::CERTAINTY: {
      // Mean over states of max_a exp(Q/T) / sum_a exp(Q/T) (table 2.1), computed stably.
      const Values& q = c.table->values();
      double sum = 0.0;
      for (Eigen::Index s = 0; s < q.rows(); ++s) {
        const double m = q.row(s).maxCoeff();
        sum += 1.0 / ((q.row(s).array() - m) / temperature).exp().sum();
      }
      return sum / static_cast<double>(q.rows());
    }
  }
  throw std::invalid_argument("unknown expertness measure");
}

std::vector<double> WssWeights(const std::vector<double>& e, std::size_t i, double alpha) {
  std::vector<double> w(e.size(), 0.0);
  double more = 0.0;  // sum over the more expert learners of (e_k - e_i)
  for (std::size_t k = 0; k < e.size(); ++k) {
    if (e[k] > e[i]) more += e[k] - e[i];
  }
  if (more <= 0.0) {  // nobody is more expert: keep one's own table
    w[i] = 1.0;
    return w;
  }
  w[i] = 1.0 - alpha;
  for (std::size_t j = 0; j < e.size(); ++j) {
    if (e[j] > e[i]) w[j] = alpha * (e[j] - e[i]) / more;
  }
  return w;
}

}  // namespace brids::coordinator
