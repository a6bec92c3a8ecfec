#include "deploy/experiment/sweep.hpp"

#include <fstream>
#include <iomanip>
#include <sstream>

namespace brids::deploy {
namespace {

std::string Cell(const Interval& i) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << i.mean << " +- " << i.half_width;
  return s.str();
}

std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

}  // namespace

std::vector<SweepVariant> DefaultSweep() {
  return {
      {"baseline", {}},
      {"frame WORLD", {"learning.state.frame=WORLD"}},
      {"frame INSECT_GOAL", {"learning.state.frame=INSECT_GOAL"}},
      {"initial Q 0.5", {"learning.q.initial_q=0.5"}},
      {"initial Q 1", {"learning.q.initial_q=1"}},
      {"initial Q -0.5", {"learning.q.initial_q=-0.5"}},
      {"credit TEAM", {"learning.reward.credit=TEAM"}},
      {"reward NORMAL", {"learning.reward.kind=NORMAL"}},
      {"step 15 mm", {"learning.actions.step_mm=15"}},
      {"step 32.2 mm (wheel limit)", {"learning.actions.step_mm=32.2"}},
      {"stay action", {"learning.actions.include_stay=true"}},
      {"alpha 0.1", {"learning.q.alpha=0.1"}},
      {"alpha 0.6", {"learning.q.alpha=0.6"}},
      {"gamma 0.5", {"learning.q.gamma=0.5"}},
      {"gamma 0.95", {"learning.q.gamma=0.95"}},
      {"epsilon 0.05", {"learning.q.epsilon=0.05"}},
      {"epsilon 0.2", {"learning.q.epsilon=0.2"}},
      {"epsilon 0.2 decay 0.6", {"learning.q.epsilon=0.2", "learning.q.epsilon_decay=0.6"}},
      {"insect noise x0.5", {"world.insect.noise_near_mm=0.5", "world.insect.noise_far_mm=1.5"}},
      {"insect noise x2", {"world.insect.noise_near_mm=2", "world.insect.noise_far_mm=6"}},
      {"insect speed 4", {"world.insect.speed_mm=4"}},
      {"reaction radius 150", {"world.insect.reaction_radius_mm=150"}},
      {"end on arrival", {"episode.end_on_arrival=true"}},
      {"share every 2", {"sharing.period_episodes=2"}},
  };
}

std::vector<SweepRow> RunSweep(const config::LoadedConfig& base,
                               const std::vector<SweepVariant>& variants,
                               const std::vector<std::uint64_t>& seeds, unsigned jobs) {
  std::vector<Arm> arms;
  for (const auto& a : DefaultArms()) {
    if (a.name == "none/fuzzy" || a.name == "equal/fuzzy" || a.name == "score_weighted/fuzzy") {
      arms.push_back(a);
    }
  }
  // The variant's overrides come last: a variant of the reward kind replaces the arm's.
  std::vector<SweepRow> rows;
  for (const auto& v : variants) {
    config::LoadedConfig cfg = base;
    std::vector<Arm> varms = arms;
    for (auto& a : varms)
      a.overrides.insert(a.overrides.end(), v.overrides.begin(), v.overrides.end());
    for (const auto& o : v.overrides) config::ApplyOverride(cfg.config, o);
    StudyOptions opt;
    opt.seeds = seeds;
    opt.jobs = jobs;
    const StudyResult r = RunStudy(cfg, varms, opt);
    const std::uint32_t last = r.episodes;
    auto at = [&](const std::string& name) -> const ArmRuns& {
      for (const auto& a : r.arms) {
        if (a.arm.name == name) return a;
      }
      throw std::logic_error("sweep: arm " + name + " missing");
    };
    SweepRow row;
    row.variant = v;
    row.none = Summarize(at("none/fuzzy"), r.iterations).back();
    row.equal = Summarize(at("equal/fuzzy"), r.iterations).back();
    row.score_weighted = Summarize(at("score_weighted/fuzzy"), r.iterations).back();
    row.herder = Summarize(at("herder"), r.iterations).back();
    row.sw_vs_equal = Compare(at("score_weighted/fuzzy"), at("equal/fuzzy"), last, r.iterations);
    row.equal_vs_none = Compare(at("equal/fuzzy"), at("none/fuzzy"), last, r.iterations);
    rows.push_back(std::move(row));
  }
  return rows;
}

void PrintSweep(std::ostream& out, const std::vector<SweepRow>& rows, const StudyProvenance& p) {
  out << "Sensitivity sweep: arrival iteration at the last episode, mean +- 95 % CI (non-arrivals "
         "= cap), success %; paired differences over the same seeds\n"
      << p.CommentLines();
  out << std::left << std::setw(24) << "variant" << std::right << std::setw(20) << "none"
      << std::setw(20) << "equal" << std::setw(20) << "score_weighted" << std::setw(20) << "herder"
      << std::setw(22) << "sw - equal (p)" << std::setw(22) << "equal - none (p)"
      << "\n";
  for (const auto& r : rows) {
    auto cell = [](const EpisodeSummary& s) {
      std::ostringstream c;
      c << Cell(s.arrival) << " " << std::fixed << std::setprecision(0) << 100.0 * s.success_rate
        << "%";
      return c.str();
    };
    auto diff = [](const PairedComparison& c) {
      std::ostringstream d;
      d << Cell(c.arrival_diff) << " (" << std::setprecision(2) << c.arrival_test.p_two_sided
        << ")";
      return d.str();
    };
    out << std::left << std::setw(24) << r.variant.name << std::right << std::setw(20)
        << cell(r.none) << std::setw(20) << cell(r.equal) << std::setw(20) << cell(r.score_weighted)
        << std::setw(20) << cell(r.herder) << std::setw(22) << diff(r.sw_vs_equal) << std::setw(22)
        << diff(r.equal_vs_none) << "\n";
  }
}

void WriteSweepCsv(const std::filesystem::path& file, const std::vector<SweepRow>& rows,
                   const StudyProvenance& p) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  out << "# brids sensitivity sweep (last episode; arrival non-arrivals = cap)\n"
      << p.CommentLines() << std::setprecision(8);
  out << "variant,overrides";
  for (const char* a : {"none", "equal", "score_weighted", "herder"}) {
    out << "," << a << "_arrival," << a << "_arrival_hw," << a << "_success," << a << "_distance,"
        << a << "_distance_hw";
  }
  out << ",sw_minus_equal,sw_minus_equal_lo,sw_minus_equal_hi,sw_minus_equal_p"
         ",equal_minus_none,equal_minus_none_lo,equal_minus_none_hi,equal_minus_none_p\n";
  for (const auto& r : rows) {
    out << '"' << r.variant.name << "\",\"" << Joined(r.variant.overrides) << '"';
    for (const auto* s : {&r.none, &r.equal, &r.score_weighted, &r.herder}) {
      out << "," << s->arrival.mean << "," << s->arrival.half_width << "," << s->success_rate << ","
          << s->distance.mean << "," << s->distance.half_width;
    }
    for (const auto* c : {&r.sw_vs_equal, &r.equal_vs_none}) {
      out << "," << c->arrival_diff.mean << "," << c->arrival_diff.lo() << ","
          << c->arrival_diff.hi() << "," << c->arrival_test.p_two_sided;
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

}  // namespace brids::deploy
