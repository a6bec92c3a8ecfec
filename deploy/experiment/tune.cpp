#include "deploy/experiment/tune.hpp"

#include <google/protobuf/text_format.h>

#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "idl/core/file_bytes.hpp"

namespace brids::deploy {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> Words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::string Joined(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string AlternativeText(const std::vector<std::string>& alt) {
  return alt.empty() ? "-" : Joined(alt, " ");
}

}  // namespace

TuneGrid ParseTuneGrid(const std::string& text, const std::string& where) {
  TuneGrid grid;
  std::set<std::string> names;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string at = where + ":" + std::to_string(n) + ": ";
    const std::string body = Trim(line.substr(0, line.find('#')));
    if (body.empty()) continue;
    const auto colon = body.find(':');
    if (colon == std::string::npos) throw config::ConfigError(at + "expected 'key: value'");
    const std::vector<std::string> key = Words(body.substr(0, colon));
    const std::string value = Trim(body.substr(colon + 1));
    if (key.size() == 1 && key[0] == "arms") {
      grid.arms = Words(value);
      const auto all = DefaultArms();
      for (const auto& a : grid.arms) {
        bool known = false;
        for (const auto& d : all) known = known || d.name == a;
        if (!known) throw config::ConfigError(at + "arms: unknown arm '" + a + "'");
      }
    } else if (key.size() == 1 && (key[0] == "passes" || key[0] == "min_gain")) {
      std::istringstream v(value);
      double x = 0.0;
      if (!(v >> x) || !v.eof() || x < 0.0 || (key[0] == "passes" && (x < 1.0 || x > 100.0))) {
        throw config::ConfigError(at + key[0] + ": '" + value + "' is not a valid number");
      }
      if (key[0] == "passes") {
        grid.passes = static_cast<unsigned>(x);
      } else {
        grid.min_gain = x;
      }
    } else if (key.size() == 2 && key[0] == "factor") {
      TuneFactor f;
      f.name = key[1];
      if (!names.insert(f.name).second) {
        throw config::ConfigError(at + "factor '" + f.name + "' given twice");
      }
      std::istringstream alts(value);
      for (std::string alt; std::getline(alts, alt, '|');) {
        std::vector<std::string> overrides = Words(alt);
        if (overrides.size() == 1 && overrides[0] == "-") overrides.clear();
        if (overrides.empty() && Trim(alt) != "-") {
          throw config::ConfigError(at + "factor '" + f.name +
                                    "': an empty alternative (write '-' for no override)");
        }
        for (const auto& o : overrides) {
          if (o.find('=') == std::string::npos || o.front() == '=') {
            throw config::ConfigError(at + "factor '" + f.name + "': '" + o +
                                      "' is not a dotted.path=value override");
          }
        }
        f.alternatives.push_back(std::move(overrides));
      }
      if (value.empty() || value.back() == '|') {
        throw config::ConfigError(at + "factor '" + f.name + "': an empty alternative");
      }
      grid.factors.push_back(std::move(f));
    } else {
      throw config::ConfigError(at + "unknown key '" + Trim(body.substr(0, colon)) +
                                "' (arms, passes, min_gain, factor NAME)");
    }
  }
  if (grid.arms.empty()) throw config::ConfigError(where + ": no 'arms:' line");
  if (grid.factors.empty()) throw config::ConfigError(where + ": no 'factor' line");
  return grid;
}

TuneGrid LoadTuneGrid(const std::filesystem::path& file) {
  const std::optional<std::string> text = ReadFileBytes(file);
  if (!text) throw config::ConfigError(file.string() + ": cannot open the tuning grid");
  return ParseTuneGrid(*text, file.string());
}

std::vector<std::string> ChoiceOverrides(const TuneGrid& grid, const TuneChoice& choice) {
  std::vector<std::string> out;
  for (std::size_t f = 0; f < grid.factors.size(); ++f) {
    const auto& alt = grid.factors[f].alternatives.at(choice.at(f));
    out.insert(out.end(), alt.begin(), alt.end());
  }
  return out;
}

TuneResult CoordinateDescent(const TuneGrid& grid, const TuneEvaluator& evaluate) {
  TuneResult r;
  std::map<TuneChoice, double> seen;
  auto run = [&](const TuneChoice& c, unsigned pass, const std::string& moved) {
    const auto it = seen.find(c);
    if (it != seen.end()) return it->second;
    TuneEvaluation e;
    e.choice = c;
    e.pass = pass;
    e.moved = moved;
    evaluate(e);
    seen.emplace(c, e.objective);
    r.evaluations.push_back(std::move(e));
    return r.evaluations.back().objective;
  };
  r.best.assign(grid.factors.size(), 0);
  r.best_objective = run(r.best, 0, "");
  r.evaluations.back().accepted = true;
  for (unsigned pass = 1; pass <= grid.passes; ++pass) {
    r.passes_run = pass;
    bool moved = false;
    for (std::size_t f = 0; f < grid.factors.size(); ++f) {
      // The incumbent of this factor's turn: every alternative is compared with it, the best
      // one (first on ties) wins if it gains more than min_gain.
      const TuneChoice incumbent = r.best;
      const double incumbent_objective = r.best_objective;
      std::size_t winner = incumbent[f];
      double winner_objective = incumbent_objective;
      for (std::size_t a = 0; a < grid.factors[f].alternatives.size(); ++a) {
        if (a == incumbent[f]) continue;
        TuneChoice c = incumbent;
        c[f] = a;
        const double obj = run(c, pass, grid.factors[f].name);
        if (obj < winner_objective) {
          winner = a;
          winner_objective = obj;
        }
      }
      if (winner != incumbent[f] && winner_objective < incumbent_objective - grid.min_gain) {
        r.best[f] = winner;
        r.best_objective = winner_objective;
        for (auto& e : r.evaluations) e.accepted = e.accepted || e.choice == r.best;
        moved = true;
      }
    }
    if (!moved) break;
  }
  return r;
}

TuneResult RunTune(const config::LoadedConfig& base, const TuneGrid& grid,
                   const std::vector<std::uint64_t>& seeds, unsigned jobs, std::ostream* progress) {
  std::vector<Arm> arms;
  for (const auto& name : grid.arms) {
    for (const auto& a : DefaultArms()) {
      if (a.name == name) arms.push_back(a);
    }
  }
  StudyOptions options;
  options.seeds = seeds;
  options.jobs = jobs;
  options.with_references = false;
  return CoordinateDescent(grid, [&](TuneEvaluation& e) {
    config::LoadedConfig cfg = base;
    const auto overrides = ChoiceOverrides(grid, e.choice);
    try {
      for (const auto& o : overrides) config::ApplyOverride(cfg.config, o);
      config::CheckConfig(cfg.config, cfg.file.string() + " (tuning candidate)",
                          config::Deployment::kInProcess);
    } catch (const config::ConfigError& err) {
      throw config::ConfigError("tuning candidate '" + Joined(overrides, " ") + "': " + err.what());
    }
    const StudyResult r = RunStudy(cfg, arms, options);
    double sum = 0.0;
    for (const auto& a : r.arms) {
      // The objective is the training episodes' (a greedy-evaluation base adds "@greedy" arms).
      if (a.arm.name.ends_with(kGreedySuffix)) continue;
      e.arms.push_back(Summarize(a, r.iterations).back());
      sum += e.arms.back().arrival.mean;
    }
    e.objective = sum / static_cast<double>(e.arms.size());
    if (progress != nullptr) {
      // The start point in full, then only the varied factor's alternative.
      std::string what = Joined(overrides, " ");
      for (std::size_t f = 0; f < grid.factors.size(); ++f) {
        if (grid.factors[f].name == e.moved) {
          what = AlternativeText(grid.factors[f].alternatives[e.choice[f]]);
        }
      }
      *progress << "tune: pass " << e.pass << " " << std::left << std::setw(16)
                << (e.moved.empty() ? "start" : e.moved) << std::right << std::fixed
                << std::setprecision(1) << std::setw(7) << e.objective << "  " << what << "\n"
                << std::flush;
    }
  });
}

void PrintTune(std::ostream& out, const TuneGrid& grid, const TuneResult& r,
               const StudyProvenance& p) {
  out << "Tuning search (coordinate descent, " << r.evaluations.size() << " candidates, "
      << r.passes_run << " passes): objective = mean over {" << Joined(grid.arms, ", ")
      << "} of the last episode's mean arrival (non-arrivals = cap)\n"
      << p.CommentLines();
  out << "chosen (objective " << std::fixed << std::setprecision(1) << r.best_objective << "):\n";
  for (std::size_t f = 0; f < grid.factors.size(); ++f) {
    out << "  " << std::left << std::setw(16) << grid.factors[f].name << " "
        << AlternativeText(grid.factors[f].alternatives[r.best[f]]) << "\n";
  }
  for (const auto& e : r.evaluations) {
    if (e.choice != r.best) continue;
    for (std::size_t a = 0; a < e.arms.size(); ++a) {
      out << "  " << std::left << std::setw(22) << grid.arms[a] << std::right
          << e.arms[a].arrival.mean << " +- " << e.arms[a].arrival.half_width << " ("
          << std::setprecision(0) << 100.0 * e.arms[a].success_rate << " %)" << std::setprecision(1)
          << "\n";
    }
  }
}

void WriteTuneCsv(const std::filesystem::path& file, const TuneGrid& grid, const TuneResult& r,
                  const StudyProvenance& p) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  out << "# brids tuning search: one row per candidate, in evaluation order (objective = mean "
         "over the arms of the last episode's mean arrival, non-arrivals = cap)\n"
      << p.CommentLines() << "# arms=" << Joined(grid.arms, " ") << "\n"
      << std::setprecision(8);
  out << "index,pass,moved,accepted,chosen,objective";
  for (const auto& f : grid.factors) out << "," << f.name;
  for (const auto& a : grid.arms) out << "," << a << "_arrival," << a << "_hw," << a << "_success";
  out << "\n";
  for (std::size_t i = 0; i < r.evaluations.size(); ++i) {
    const auto& e = r.evaluations[i];
    out << i << "," << e.pass << "," << (e.moved.empty() ? "start" : e.moved) << ","
        << (e.accepted ? 1 : 0) << "," << (e.choice == r.best ? 1 : 0) << "," << e.objective;
    for (std::size_t f = 0; f < grid.factors.size(); ++f) {
      out << ",\"" << AlternativeText(grid.factors[f].alternatives[e.choice[f]]) << '"';
    }
    for (const auto& s : e.arms) {
      out << "," << s.arrival.mean << "," << s.arrival.half_width << "," << s.success_rate;
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

std::string FrozenConfigText(const TuneGrid& grid, const TuneChoice& choice,
                             const std::vector<std::string>& base_overrides,
                             const std::string& base_file, const std::string& header) {
  config::Config delta;
  for (const auto& o : base_overrides) config::ApplyOverride(delta, o);
  for (const auto& o : ChoiceOverrides(grid, choice)) config::ApplyOverride(delta, o);
  std::string fields;
  google::protobuf::TextFormat::PrintToString(delta, &fields);
  std::ostringstream s;
  s << header << "base: \"" << base_file << "\"\n\n" << fields;
  return s.str();
}

std::vector<HerderMatch> MatchHerder(const StudyResult& r, const std::string& herder,
                                     double factor) {
  const ArmRuns* h = nullptr;
  for (const auto& a : r.arms) {
    if (a.arm.name == herder) h = &a;
  }
  if (h == nullptr) throw std::invalid_argument("MatchHerder: no arm '" + herder + "'");
  std::vector<HerderMatch> out;
  for (const auto& a : r.arms) {
    if (a.arm.reference) continue;
    if (a.runs.size() != h->runs.size()) {
      throw std::invalid_argument("MatchHerder: arm '" + a.arm.name + "' has " +
                                  std::to_string(a.runs.size()) + " seeds, '" + herder + "' " +
                                  std::to_string(h->runs.size()));
    }
    const auto summary = Summarize(a, r.iterations);
    for (std::size_t e = 0; e < summary.size(); ++e) {
      std::vector<double> learned, scaled;
      double herder_sum = 0.0;
      for (std::size_t s = 0; s < a.runs.size(); ++s) {
        learned.push_back(ArrivalOrCap(a.runs[s].at(e), r.iterations));
        const double hv = ArrivalOrCap(h->runs[s].at(e), r.iterations);
        herder_sum += hv;
        scaled.push_back(factor * hv);
      }
      HerderMatch m;
      m.arm = a.arm.name;
      m.episode = static_cast<std::uint32_t>(e + 1);
      m.learned_mean = summary[e].arrival.mean;
      m.herder_mean = learned.empty() ? 0.0 : herder_sum / static_cast<double>(learned.size());
      m.ratio = m.herder_mean > 0.0 ? m.learned_mean / m.herder_mean : 0.0;
      m.excess = PairedDifference(learned, scaled);
      m.success_rate = summary[e].success_rate;
      out.push_back(m);
    }
  }
  return out;
}

FirstMatch FirstHerderMatch(const std::vector<HerderMatch>& rows, const std::string& arm,
                            double success) {
  FirstMatch f;
  for (const auto& m : rows) {
    if (m.arm != arm) continue;
    if (f.success_reached == 0 && m.success_rate >= success) f.success_reached = m.episode;
    if (f.mean_within == 0 && m.excess.mean <= 0.0) f.mean_within = m.episode;
    if (f.interval_within == 0 && m.excess.hi() <= 0.0) f.interval_within = m.episode;
  }
  return f;
}

void WriteHerderMatchCsv(const std::filesystem::path& file, const std::vector<HerderMatch>& rows,
                         double factor, const StudyProvenance& p) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  out << "# brids study: learned arrival against " << factor
      << " x the hand-coded reference on the same seeds (non-arrivals = cap)\n"
      << p.CommentLines() << "# factor=" << factor << "\n"
      << std::setprecision(8);
  out << "arm,episode,learned_mean,reference_mean,ratio,excess_mean,excess_lo,excess_hi,"
         "success_rate,n\n";
  for (const auto& m : rows) {
    out << m.arm << "," << m.episode << "," << m.learned_mean << "," << m.herder_mean << ","
        << m.ratio << "," << m.excess.mean << "," << m.excess.lo() << "," << m.excess.hi() << ","
        << m.success_rate << "," << m.excess.n << "\n";
  }
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

void PrintHerderMatch(std::ostream& out, const std::vector<HerderMatch>& rows, double factor,
                      double success) {
  out << "\nAgainst the hand-coded reference (same seeds): first episode whose mean arrival is "
         "within "
      << factor << "x the reference's, and where the 95 % interval of learned - " << factor
      << " x reference is all <= 0; the last episode's ratio and success\n";
  std::vector<std::string> arms;
  for (const auto& m : rows) {
    if (arms.empty() || arms.back() != m.arm) arms.push_back(m.arm);
  }
  out << std::left << std::setw(24) << "arm" << std::right << std::setw(14) << "mean within"
      << std::setw(18) << "interval within" << std::setw(14) << "success aim" << std::setw(12)
      << "last ratio" << std::setw(24) << "last excess" << std::setw(10) << "success"
      << "\n";
  for (const auto& arm : arms) {
    const FirstMatch f = FirstHerderMatch(rows, arm, success);
    const HerderMatch* last = nullptr;
    for (const auto& m : rows) {
      if (m.arm == arm) last = &m;
    }
    auto ep = [](std::uint32_t e) { return e == 0 ? std::string("never") : std::to_string(e); };
    std::ostringstream excess;
    excess << std::fixed << std::setprecision(1) << last->excess.mean << " +- "
           << last->excess.half_width;
    std::ostringstream ratio, rate;
    ratio << std::fixed << std::setprecision(3) << last->ratio;
    rate << std::fixed << std::setprecision(0) << 100.0 * last->success_rate << "%";
    out << std::left << std::setw(24) << arm << std::right << std::setw(14) << ep(f.mean_within)
        << std::setw(18) << ep(f.interval_within) << std::setw(14) << ep(f.success_reached)
        << std::setw(12) << ratio.str() << std::setw(24) << excess.str() << std::setw(10)
        << rate.str() << "\n";
  }
}

}  // namespace brids::deploy
