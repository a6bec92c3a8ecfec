#include "deploy/experiment/study_report.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <map>
#include <numbers>
#include <sstream>

#include "agents/learning/state_space.hpp"
#include "deploy/runner/episode_runner.hpp"

namespace brids::deploy {
namespace {

std::ofstream OpenCsv(const std::filesystem::path& file, const StudyProvenance& p,
                      const std::string& what) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  out << "# brids study: " << what << "\n" << p.CommentLines();
  out << std::setprecision(10);
  return out;
}

void Check(const std::ofstream& out, const std::filesystem::path& file) {
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

std::string Suffix(const std::string& name) {
  const auto slash = name.find('/');
  return slash == std::string::npos ? "" : name.substr(slash);
}

std::string Stem(const std::string& name) { return name.substr(0, name.find('/')); }

std::string Cell(const Interval& i, int precision) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << i.mean << " +- " << i.half_width;
  return s.str();
}

void PrintTable(std::ostream& out, const StudyResult& r, bool arrival) {
  out << std::left << std::setw(24) << "arm";
  for (std::uint32_t e = 1; e <= r.episodes; ++e) {
    out << std::right << std::setw(arrival ? 22 : 17) << ("episode " + std::to_string(e));
  }
  out << "\n";
  for (const auto& arm : r.arms) {
    const auto s = Summarize(arm, r.iterations);
    out << std::left << std::setw(24) << arm.arm.name << std::right;
    for (const auto& e : s) {
      if (arrival) {
        std::ostringstream c;
        c << Cell(e.arrival, 1) << " (" << std::setprecision(0) << std::fixed
          << 100.0 * e.success_rate << "%)";
        out << std::setw(22) << c.str();
      } else {
        out << std::setw(17) << Cell(e.distance, 1);
      }
    }
    out << "\n";
  }
}

}  // namespace

StudyProvenance StudyProvenance::Of(const std::string& config_file,
                                    std::vector<std::uint64_t> seeds,
                                    std::vector<std::string> overrides) {
  const char* commit = std::getenv("BRIDS_COMMIT");
  return {config_file, commit != nullptr && *commit != '\0' ? commit : "unknown", std::move(seeds),
          std::move(overrides)};
}

std::string StudyProvenance::CommentLines() const {
  std::ostringstream s;
  s << "# config=" << config_file << "\n# commit=" << commit << "\n# seeds=" << SeedListText(seeds)
    << "\n";
  for (const auto& o : overrides) s << "# override=" << o << "\n";
  return s.str();
}

std::string SeedListText(const std::vector<std::uint64_t>& seeds) {
  std::ostringstream s;
  for (std::size_t i = 0; i < seeds.size();) {
    std::size_t j = i;
    while (j + 1 < seeds.size() && seeds[j + 1] == seeds[j] + 1) ++j;
    if (i > 0) s << ",";
    s << seeds[i];
    if (j > i) s << "-" << seeds[j];
    i = j + 1;
  }
  return s.str();
}

std::vector<std::pair<std::size_t, std::size_t>> ComparisonPairs(const StudyResult& r) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::size_t herder = r.arms.size();
  for (std::size_t i = 0; i < r.arms.size(); ++i) {
    if (r.arms[i].arm.name == ReferenceName(ReferencePolicy::kHerder) ||
        r.arms[i].arm.name == ReferenceName(ReferencePolicy::kLeader)) {
      herder = i;
    }
  }
  for (std::size_t i = 0; i < r.arms.size(); ++i) {
    if (r.arms[i].arm.reference) continue;
    for (std::size_t j = i + 1; j < r.arms.size(); ++j) {
      if (r.arms[j].arm.reference) continue;
      const auto& a = r.arms[i].arm.name;
      const auto& b = r.arms[j].arm.name;
      if (Suffix(a) == Suffix(b) || Stem(a) == Stem(b)) pairs.emplace_back(i, j);
    }
    if (herder < r.arms.size()) pairs.emplace_back(i, herder);
  }
  return pairs;
}

void PrintStudy(std::ostream& out, const StudyResult& r, const StudyProvenance& p) {
  std::size_t n = r.arms.empty() ? 0 : r.arms.front().runs.size();
  out << "BRIDS study: " << r.arms.size() << " arms x " << n << " seeds, " << r.episodes
      << " episodes x " << r.iterations << " iterations\n"
      << p.CommentLines();
  out << "\nTable 3.4 (reproduced): mean arrival iteration +- 95 % CI (Student t) over seeds,\n"
         "non-arrivals counted as "
      << r.iterations << "; in brackets the success rate (arrival within " << r.iterations
      << " iterations).\nreferences: random moves, hand-coded herder (repel model) or leader "
         "(odor model), straight-line bound "
         "(insect-goal distance / insect speed)\n";
  PrintTable(out, r, true);
  out << "\nTable 3.5 (reproduced): mean insect-goal distance over the trajectory (mm) +- 95 % "
         "CI\n";
  PrintTable(out, r, false);

  out << "\nPaired comparisons at episode " << r.episodes
      << " over the same seeds (a - b; negative arrival = a is faster):\n";
  out << std::left << std::setw(46) << "a vs b" << std::right << std::setw(22) << "arrival diff"
      << std::setw(11) << "Wilcoxon p" << std::setw(20) << "distance diff" << std::setw(11)
      << "Wilcoxon p"
      << "\n";
  for (const auto& [i, j] : ComparisonPairs(r)) {
    if (r.arms[j].arm.reference) continue;
    const auto c = Compare(r.arms[i], r.arms[j], r.episodes, r.iterations);
    std::ostringstream pa, pd;
    pa << std::setprecision(2) << c.arrival_test.p_two_sided;
    pd << std::setprecision(2) << c.distance_test.p_two_sided;
    out << std::left << std::setw(46) << (c.a + " vs " + c.b) << std::right << std::setw(22)
        << Cell(c.arrival_diff, 1) << std::setw(11) << pa.str() << std::setw(20)
        << Cell(c.distance_diff, 1) << std::setw(11) << pd.str() << "\n";
  }
}

void WriteStudyCsvs(const std::filesystem::path& dir, const StudyResult& r,
                    const StudyProvenance& p) {
  {
    const auto f = dir / "runs.csv";
    auto out = OpenCsv(f, p, "one row per arm, seed and episode");
    out << "arm,seed_index,episode,arrived,arrival_iteration,arrival_or_cap,mean_goal_distance_mm,"
           "start_goal_distance_mm\n";
    for (const auto& a : r.arms) {
      for (std::size_t s = 0; s < a.runs.size(); ++s) {
        for (std::size_t e = 0; e < a.runs[s].size(); ++e) {
          const auto& o = a.runs[s][e];
          out << a.arm.name << "," << s << "," << e + 1 << "," << (o.arrival ? 1 : 0) << ","
              << (o.arrival ? std::to_string(*o.arrival) : "") << ","
              << ArrivalOrCap(o, r.iterations) << "," << o.mean_goal_distance_mm << ","
              << o.start_goal_distance_mm << "\n";
        }
      }
    }
    Check(out, f);
  }
  {
    const auto f = dir / "agents.csv";
    auto out =
        OpenCsv(f, p,
                "each agent's fuzzy expertise score (table 3.2) and merge weight per learned "
                "arm, seed and episode (weight: its table's weight in the merge after the "
                "episode; wss: its weight on its own table; 1 when nothing is shared)");
    out << "arm,seed_index,seed,episode,agent_id,score,weight,shared,average_reward,"
           "positive_fraction,abs_average_reward\n";
    for (const auto& a : r.arms) {
      for (std::size_t s = 0; s < a.runs.size(); ++s) {
        const std::string seed = s < p.seeds.size() ? std::to_string(p.seeds[s]) : "";
        for (std::size_t e = 0; e < a.runs[s].size(); ++e) {
          for (const auto& g : a.runs[s][e].agents) {
            out << a.arm.name << "," << s << "," << seed << "," << e + 1 << "," << g.agent_id << ","
                << g.score << "," << g.weight << "," << (a.runs[s][e].shared ? 1 : 0) << ","
                << g.average_reward << "," << g.positive_fraction << "," << g.abs_average_reward
                << "\n";
          }
        }
      }
    }
    Check(out, f);
  }
  {
    const auto f = dir / "agent_scores.csv";
    auto out = OpenCsv(f, p,
                       "mean +- 95 % CI over seeds of each agent's expertise score and merge "
                       "weight per learned arm and episode");
    out << "arm,arm_index,episode,agent_id,score_mean,score_lo,score_hi,weight_mean,weight_lo,"
           "weight_hi,n\n";
    // Rows run arm, agent, episode: one agent's episodes are contiguous (a plotted line).
    for (std::size_t ai = 0; ai < r.arms.size(); ++ai) {
      const auto& a = r.arms[ai];
      // [agent id][episode index] -> (scores, weights) over seeds
      std::map<std::uint32_t,
               std::map<std::size_t, std::pair<std::vector<double>, std::vector<double>>>>
          by_agent;
      for (const auto& run : a.runs) {
        for (std::size_t e = 0; e < run.size(); ++e) {
          for (const auto& g : run[e].agents) {
            by_agent[g.agent_id][e].first.push_back(g.score);
            by_agent[g.agent_id][e].second.push_back(g.weight);
          }
        }
      }
      for (const auto& [id, episodes] : by_agent) {
        for (const auto& [e, v] : episodes) {
          const Interval sc = MeanInterval(v.first);
          const Interval w = MeanInterval(v.second);
          out << a.arm.name << "," << ai << "," << e + 1 << "," << id << "," << sc.mean << ","
              << sc.lo() << "," << sc.hi() << "," << w.mean << "," << w.lo() << "," << w.hi() << ","
              << sc.n << "\n";
        }
        out << "\n";  // a blank line ends a gnuplot line segment
      }
    }
    Check(out, f);
  }
  for (const bool arrival : {true, false}) {
    const auto f = dir / (arrival ? "arrival.csv" : "distance.csv");
    auto out = OpenCsv(f, p,
                       arrival ? "table 3.4: arrival iteration (non-arrivals counted as the cap)"
                               : "table 3.5: mean insect-goal distance over the trajectory (mm)");
    out << "# cap=" << r.iterations << "\n";
    out << "arm,arm_index,episode,mean,ci_lo,ci_hi,half_width,sd,n,success_rate\n";
    for (std::size_t a = 0; a < r.arms.size(); ++a) {
      const auto s = Summarize(r.arms[a], r.iterations);
      for (std::size_t e = 0; e < s.size(); ++e) {
        const Interval& i = arrival ? s[e].arrival : s[e].distance;
        out << r.arms[a].arm.name << "," << a << "," << e + 1 << "," << i.mean << "," << i.lo()
            << "," << i.hi() << "," << i.half_width << "," << i.sd << "," << i.n << ","
            << s[e].success_rate << "\n";
      }
    }
    Check(out, f);
  }
  {
    const auto f = dir / "paired.csv";
    auto out = OpenCsv(f, p, "paired comparisons over the same seeds (a - b)");
    out << "a,b,episode,arrival_diff_mean,arrival_diff_lo,arrival_diff_hi,arrival_wilcoxon_p,"
           "distance_diff_mean,distance_diff_lo,distance_diff_hi,distance_wilcoxon_p,n\n";
    for (const auto& [i, j] : ComparisonPairs(r)) {
      for (std::uint32_t e = 1; e <= r.episodes; ++e) {
        const auto c = Compare(r.arms[i], r.arms[j], e, r.iterations);
        out << c.a << "," << c.b << "," << e << "," << c.arrival_diff.mean << ","
            << c.arrival_diff.lo() << "," << c.arrival_diff.hi() << ","
            << c.arrival_test.p_two_sided << "," << c.distance_diff.mean << ","
            << c.distance_diff.lo() << "," << c.distance_diff.hi() << ","
            << c.distance_test.p_two_sided << "," << c.arrival_diff.n << "\n";
      }
    }
    Check(out, f);
  }
  {
    const auto f = dir / "per_iteration.csv";
    auto out = OpenCsv(f, p, "mean insect-goal distance per iteration over seeds (mm)");
    out << "arm,arm_index,episode,iteration,mean_distance_mm\n";
    out << std::setprecision(6);
    for (std::size_t a = 0; a < r.arms.size(); ++a) {
      const auto& t = r.arms[a].mean_distance;
      for (std::size_t e = 0; e < t.size(); ++e) {
        for (std::size_t k = 0; k < t[e].size(); ++k) {
          out << r.arms[a].arm.name << "," << a << "," << e + 1 << "," << k + 1 << "," << t[e][k]
              << "\n";
        }
        out << "\n";  // a blank line ends a gnuplot line segment
      }
    }
    Check(out, f);
  }
}

TracedRun TraceRun(const config::LoadedConfig& base, const Arm& arm, std::uint64_t seed) {
  config::LoadedConfig cfg = base;
  for (const auto& o : arm.overrides) config::ApplyOverride(cfg.config, o);
  cfg.config.mutable_run()->set_seed(seed);
  config::CheckConfig(cfg.config, cfg.file.string(), config::Deployment::kInProcess);
  TracedRun t;
  t.arm = arm.name;
  t.seed = seed;
  InProcessRun run(cfg);
  RunResult r = run.Run([&](const FrameSample& f) {
    TracedRun::Frame fr{f.episode, f.iteration, f.world.insect.position, {}, f.goal_distance_mm};
    for (const auto& rb : f.world.robots) fr.robots.push_back(rb.position);
    t.frames.push_back(std::move(fr));
  });
  t.final_tables = std::move(r.final_tables);
  return t;
}

void WriteTrajectoryCsv(const std::filesystem::path& file, const std::vector<TracedRun>& runs,
                        const StudyProvenance& p) {
  auto out = OpenCsv(file, p, "traced runs (figs. 3.8-3.9)");
  const std::size_t robots =
      runs.empty() || runs.front().frames.empty() ? 0 : runs.front().frames.front().robots.size();
  out << "arm,seed,episode,iteration,insect_x,insect_y";
  for (std::size_t i = 1; i <= robots; ++i) out << ",robot" << i << "_x,robot" << i << "_y";
  out << ",distance_mm\n";
  out << std::setprecision(7);
  for (const auto& r : runs) {
    std::uint32_t last_episode = 0;
    for (const auto& f : r.frames) {
      if (last_episode != 0 && f.episode != last_episode) out << "\n";
      last_episode = f.episode;
      out << r.arm << "," << r.seed << "," << f.episode << "," << f.iteration << "," << f.insect.x()
          << "," << f.insect.y();
      for (std::size_t i = 0; i < robots; ++i) {
        const Vec2 v = i < f.robots.size() ? f.robots[i] : Vec2::Zero();
        out << "," << v.x() << "," << v.y();
      }
      out << "," << f.distance << "\n";
    }
    out << "\n";
  }
  Check(out, file);
}

void WritePolicyCsv(const std::filesystem::path& file, const TracedRun& run,
                    const config::LoadedConfig& base, const StudyProvenance& p) {
  auto out = OpenCsv(file, p,
                     "greedy policy of agent 1 after the last episode, goal bearing bin 0 (goal "
                     "to the right); ring = distance bin, angle = centre of the robot-bearing "
                     "bin from the insect");
  out << "# arm=" << run.arm << "\n# seed=" << run.seed << "\n";
  out << "distance_bin,phi_bin,action,visits,x,y,dx,dy\n";
  if (run.final_tables.empty()) return;
  const auto& q = run.final_tables.front();
  const agents::StateSpace states(base.config.learning().state());
  const std::uint32_t n_actions = q.actions();
  for (std::uint32_t d = 0; d < states.distance_bins(); ++d) {
    for (std::uint32_t j = 0; j < states.phi_bins(); ++j) {
      const std::uint32_t s =
          ((d * states.theta_bins() + 0) * states.phi_bins() + j) * states.teammate_bins();
      if (s >= q.states()) continue;
      std::uint64_t visits = 0;
      for (std::uint32_t a = 0; a < n_actions; ++a) visits += q.visits(s, a);
      const std::uint32_t a = q.GreedyFirst(s);
      const double phi = states.PhiCentre(j);
      const double ring = d + 1.0;
      const bool stay = a >= 8;
      const double dir = 2.0 * std::numbers::pi * a / 8.0;
      out << d << "," << j << "," << a << "," << visits << "," << ring * std::cos(phi) << ","
          << ring * std::sin(phi) << "," << (stay ? 0.0 : 0.4 * std::cos(dir)) << ","
          << (stay ? 0.0 : 0.4 * std::sin(dir)) << "\n";
    }
  }
  Check(out, file);
}

}  // namespace brids::deploy
