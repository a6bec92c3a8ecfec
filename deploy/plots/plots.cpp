#include "deploy/plots/plots.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace brids::plots {
namespace {

// A gnuplot single-quoted string literal.
std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}
std::string QuotePath(const std::filesystem::path& p) { return Quote(p.string()); }
std::string Number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void RequireFile(const std::filesystem::path& f, const std::filesystem::path& png) {
  if (!std::filesystem::is_regular_file(f)) {
    throw std::runtime_error(png.string() + ": input " + f.string() + " not found");
  }
}

std::string Header(const std::filesystem::path& png, int width, int height,
                   const std::filesystem::path& provenance_csv) {
  std::ostringstream s;
  s << "set terminal pngcairo size " << width << "," << height << " font 'Sans,10'\n"
    << "set output " << QuotePath(png) << "\n"
    << "set datafile separator ','\n"
    << "set grid lc rgb '#dddddd'\n"
    << "set bmargin 5\n"
    << "set label 99 " << Quote(ProvenanceLabel(provenance_csv))
    << " at screen 0.005,0.012 font 'Sans,7' tc rgb '#666666' noenhanced\n";
  return s.str();
}

void RunGnuplot(const std::string& script, const std::filesystem::path& png) {
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path());
  FILE* p = popen("gnuplot 2>&1", "w");
  if (p == nullptr) throw std::runtime_error(png.string() + ": cannot start gnuplot");
  std::fwrite(script.data(), 1, script.size(), p);
  const int status = pclose(p);
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(png.string() +
                             ": gnuplot failed (is gnuplot with pngcairo installed?)");
  }
  if (!std::filesystem::is_regular_file(png)) {
    throw std::runtime_error(png.string() + ": gnuplot wrote no file");
  }
}

const char* kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e",
                          "#e6ab02", "#a6761d", "#666666", "#1f78b4", "#b2182b"};
std::string Colour(std::size_t i) { return kColours[i % std::size(kColours)]; }

// "arm eq 'x'" test on the first column.
std::string ArmIs(const std::string& arm) { return "strcol(1) eq " + Quote(arm); }

// Number of comma-separated columns of the first non-comment line (the header).
int ColumnCount(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    int n = 1;
    for (char c : line) n += c == ',';
    return n;
  }
  return 0;
}

// The largest integer in 1-based column 'column' of a CSV's data lines (0 when none).
std::uint32_t MaxOfColumn(const std::filesystem::path& csv, int column) {
  std::uint32_t most = 0;
  std::ifstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ls(line);
    std::string field;
    for (int c = 0; c < column && std::getline(ls, field, ','); ++c) {
    }
    try {
      most = std::max<std::uint32_t>(most, static_cast<std::uint32_t>(std::stoul(field)));
    } catch (const std::exception&) {
      // the header line
    }
  }
  return most;
}

// The episodes of a CSV whose third column is the episode (at least 1).
std::uint32_t EpisodesOf(const std::filesystem::path& csv) {
  return std::max<std::uint32_t>(1, MaxOfColumn(csv, 3));
}

}  // namespace

std::string ProvenanceLabel(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line, label;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
    for (const char* key : {"# config=", "# commit=", "# seeds="}) {
      if (line.rfind(key, 0) == 0) label += (label.empty() ? "" : "  ") + line.substr(2);
    }
  }
  return label;
}

std::vector<std::string> ArmsOf(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv.string() + ": cannot read");
  std::vector<std::string> arms;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    const std::string arm = line.substr(0, line.find(','));
    if (arms.empty() || arms.back() != arm) {
      bool seen = false;
      for (const auto& a : arms) seen = seen || a == arm;
      if (!seen) arms.push_back(arm);
    }
  }
  return arms;
}

void PlotTrajectory(const std::filesystem::path& trajectory_csv, std::uint32_t episode,
                    const std::filesystem::path& png, const ArenaGeometry& arena) {
  RequireFile(trajectory_csv, png);
  const auto arms = ArmsOf(trajectory_csv);
  std::ostringstream s;
  s << Header(png, 640 * static_cast<int>(std::max<std::size_t>(1, arms.size())), 560,
              trajectory_csv);
  s << "set multiplot layout 1," << std::max<std::size_t>(1, arms.size()) << "\n"
    << "set size ratio -1\nset xrange [0:" << arena.width_mm
    << "]\nset yrange [0:" << arena.height_mm << "]\n"
    << "set xlabel 'x (mm)'\nset ylabel 'y (mm)'\nset key top left font ',8'\n";
  for (const auto& arm : arms) {
    s << "set title " << Quote(arm + ", episode " + std::to_string(episode)) << " noenhanced\n";
    s << "set object 1 circle at " << arena.goal_x_mm << "," << arena.goal_y_mm << " size "
      << arena.arrival_radius_mm << " fc rgb 'red' fs solid\n"
      << "set label 3 " << Quote("goal, arrival r = " + Number(arena.arrival_radius_mm) + " mm")
      << " at " << arena.goal_x_mm + 0.02 * arena.width_mm << "," << arena.goal_y_mm
      << " tc rgb 'red' font ',8'\n";
    s << "plot ";
    const std::string sel = "(" + ArmIs(arm) + " && $3==" + std::to_string(episode) + ")";
    const int robots = std::max(0, (ColumnCount(trajectory_csv) - 7) / 2);
    for (int r = 0; r < robots; ++r) {
      const int cx = 7 + 2 * r;
      s << QuotePath(trajectory_csv) << " using (" << sel << " ? $" << cx << " : NaN):" << cx + 1
        << " with lines lw 1 lc rgb '" << Colour(r + 1) << "' title 'robot " << r + 1 << "', ";
    }
    s << QuotePath(trajectory_csv) << " using (" << sel
      << " ? $5 : NaN):6 with lines lw 2.5 lc rgb 'black' title 'insect', "
      << QuotePath(trajectory_csv) << " using (" << sel
      << " && $4==1 ? $5 : NaN):6 with points pt 7 ps 1.2 lc rgb 'black' title 'insect start'\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

void PlotDistanceTrace(const std::filesystem::path& trajectory_csv, std::uint32_t episode,
                       const std::filesystem::path& png) {
  RequireFile(trajectory_csv, png);
  const auto arms = ArmsOf(trajectory_csv);
  std::ostringstream s;
  const int distance_column = ColumnCount(trajectory_csv);  // the last one
  s << Header(png, 800, 480, trajectory_csv);
  s << "set title "
    << Quote("insect-goal distance per iteration, episode " + std::to_string(episode))
    << "\nset xlabel 'iteration'\nset ylabel 'insect-goal distance (mm)'\nset yrange [0:*]\n";
  s << "plot ";
  for (std::size_t i = 0; i < arms.size(); ++i) {
    s << (i ? ", " : "") << QuotePath(trajectory_csv) << " using 4:((" << ArmIs(arms[i])
      << " && $3==" << episode << ") ? $" << distance_column << " : NaN) with lines lw 2 lc rgb '"
      << Colour(i) << "' title " << Quote(arms[i]) << " noenhanced";
  }
  s << "\n";
  RunGnuplot(s.str(), png);
}

void PlotEpisodesPerArm(const std::filesystem::path& per_iteration_csv,
                        const std::vector<std::string>& arms, const std::string& reference,
                        std::uint32_t episodes, const std::filesystem::path& png) {
  RequireFile(per_iteration_csv, png);
  const std::size_t cols = arms.size() <= 2 ? arms.size() : 3;
  const std::size_t rows = (arms.size() + cols - 1) / std::max<std::size_t>(1, cols);
  std::ostringstream s;
  s << Header(png, 420 * static_cast<int>(cols), 340 * static_cast<int>(rows) + 30,
              per_iteration_csv);
  s << "set multiplot layout " << rows << "," << cols
    << " title 'mean insect-goal distance per iteration over seeds, per episode'\n"
    << "set xlabel 'iteration'\nset ylabel 'distance (mm)'\nset yrange [0:*]\n"
    << "set key top right font ',8'\n";
  for (const auto& arm : arms) {
    s << "set title " << Quote(arm) << " noenhanced\nplot ";
    for (std::uint32_t e = 1; e <= episodes; ++e) {
      s << (e > 1 ? ", " : "") << QuotePath(per_iteration_csv) << " using 4:((" << ArmIs(arm)
        << " && $3==" << e << ") ? $5 : NaN) with lines lw 1.5 lc rgb '" << Colour(e - 1)
        << "' title 'episode " << e << "'";
    }
    if (!reference.empty()) {
      s << ", " << QuotePath(per_iteration_csv) << " using 4:((" << ArmIs(reference)
        << " && $3==1) ? $5 : NaN) with lines dt 2 lw 1.5 lc rgb 'black' title "
        << Quote(reference);
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

void PlotEpisodeIntervals(const std::filesystem::path& arrival_csv,
                          const std::filesystem::path& distance_csv,
                          const std::vector<std::string>& arms, const std::filesystem::path& png) {
  RequireFile(arrival_csv, png);
  RequireFile(distance_csv, png);
  std::ostringstream s;
  s << Header(png, 1200, 500, arrival_csv);
  s << "set multiplot layout 1,2\nset xlabel 'episode'\nset xtics 1\nset key outside right "
       "font ',8'\n";
  const double spread = 0.5;
  for (int panel = 0; panel < 2; ++panel) {
    const auto& csv = panel == 0 ? arrival_csv : distance_csv;
    s << "set title "
      << Quote(panel == 0 ? "arrival iteration (non-arrivals = cap), mean and 95 % CI"
                          : "mean insect-goal distance (mm), mean and 95 % CI")
      << "\nset ylabel " << Quote(panel == 0 ? "iteration" : "distance (mm)")
      << "\nset xrange [0.5:" << EpisodesOf(csv) << ".5]\nplot ";
    for (std::size_t i = 0; i < arms.size(); ++i) {
      const double off = arms.size() > 1 ? -spread / 2 + spread * i / (arms.size() - 1) : 0.0;
      s << (i ? ", " : "") << QuotePath(csv) << " using ((" << ArmIs(arms[i]) << ") ? $3+(" << off
        << ") : NaN):4:5:6 with yerrorlines lw 1.5 pt 7 ps 0.6 lc rgb '" << Colour(i) << "' title "
        << Quote(arms[i]) << " noenhanced";
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

void PlotPolicy(const std::filesystem::path& policy_csv, const std::filesystem::path& png) {
  RequireFile(policy_csv, png);
  std::ostringstream s;
  s << Header(png, 640, 640, policy_csv);
  s << "set title \"greedy action per state (agent 1, final table), insect at the centre, goal to "
       "the right\\nring k = robot-insect distance bin k, angle = robot bearing bin, grey = "
       "never visited\" font ',9'\n"
    << "set size ratio -1\nset xrange [-6.5:6.5]\nset yrange [-6.5:6.5]\nunset key\n"
    << "set cblabel 'visits (log10)'\nset palette defined (0 '#c6dbef', 1 '#2171b5', 2 "
       "'#08306b')\n"
    << "set object 1 circle at 0,0 size 0.25 fc rgb 'black' fs solid\n"
    << "set arrow 100 from 0,0 to 6.2,0 lw 1 dt 2 lc rgb 'red' nohead\n"
    << "set label 101 'goal' at 5.6,0.3 tc rgb 'red'\n"
    << "plot " << QuotePath(policy_csv)
    << " using 5:6:($4 > 0 ? $7 : NaN):8:(log10($4+1)) with vectors head filled size "
       "0.12,20 lw 2 lc palette, "
    << QuotePath(policy_csv)
    << " using ($4 == 0 ? $5 : NaN):6 with points pt 7 ps 0.6 lc rgb "
       "'#bbbbbb'\n";
  RunGnuplot(s.str(), png);
}

void PlotAgentScores(const std::filesystem::path& agent_scores_csv,
                     const std::vector<std::string>& arms, const std::filesystem::path& png) {
  RequireFile(agent_scores_csv, png);
  // Columns: 1 arm, 3 episode, 4 agent_id, 5-7 score mean/lo/hi, 8-10 weight mean/lo/hi.
  const std::uint32_t agents = MaxOfColumn(agent_scores_csv, 4);
  const std::size_t cols = std::min<std::size_t>(3, std::max<std::size_t>(1, arms.size()));
  const std::size_t rows = (arms.size() + cols - 1) / std::max<std::size_t>(1, cols);
  std::ostringstream s;
  s << Header(png, 420 * static_cast<int>(cols),
              340 * static_cast<int>(std::max<std::size_t>(1, rows)), agent_scores_csv);
  s << "set multiplot layout " << std::max<std::size_t>(1, rows) << "," << cols
    << " title 'expertise score (solid, mean and 95 % CI over seeds) and merge weight (dashed) "
       "per agent' font ',10'\n"
    << "set xlabel 'episode'\nset xtics 1\nset yrange [0:1.05]\nset key bottom right font ',8'\n"
    << "set xrange [0.5:" << EpisodesOf(agent_scores_csv) << ".5]\n";
  for (const auto& arm : arms) {
    s << "set title " << Quote(arm) << " noenhanced\nplot ";
    for (std::uint32_t g = 1; g <= agents; ++g) {
      const std::string when = "(" + ArmIs(arm) + " && $4 == " + std::to_string(g) + ")";
      // Agents side by side around each episode, so their bars do not hide each other.
      const double off = agents > 1 ? -0.15 + 0.3 * (g - 1) / (agents - 1) : 0.0;
      s << (g > 1 ? ", " : "") << QuotePath(agent_scores_csv) << " using (" << when << " ? $3+("
        << off << ") : NaN):5:6:7 with yerrorlines lw 1.5 pt 7 ps 0.5 lc rgb '" << Colour(g - 1)
        << "' title 'agent " << g << "', " << QuotePath(agent_scores_csv) << " using (" << when
        << " ? $3+(" << off << ") : NaN):8 with lines dt 2 lw 1.2 lc rgb '" << Colour(g - 1)
        << "' notitle";
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

std::vector<std::filesystem::path> PlotStudy(const std::filesystem::path& csv_dir,
                                             const std::filesystem::path& out_dir) {
  std::vector<std::filesystem::path> written;
  const auto trajectory = csv_dir / "trajectory.csv";
  const auto per_iteration = csv_dir / "per_iteration.csv";
  const auto arrival = csv_dir / "arrival.csv";
  const auto distance = csv_dir / "distance.csv";
  const auto policy = csv_dir / "policy.csv";

  const std::uint32_t episodes = EpisodesOf(arrival);
  std::vector<std::string> fuzzy, normal, refs;
  std::string hand_coded;  // the herder (repel model) or the leader (odor model)
  for (const auto& a : ArmsOf(arrival)) {
    if (a.ends_with("/fuzzy"))
      fuzzy.push_back(a);
    else if (a.ends_with("/normal"))
      normal.push_back(a);
    else
      refs.push_back(a);
    if (a == "herder" || a == "leader") hand_coded = a;
  }
  auto add = [&](const std::string& name) {
    written.push_back(out_dir / name);
    return written.back();
  };
  PlotTrajectory(trajectory, episodes, add("trajectory.png"));
  PlotDistanceTrace(trajectory, episodes, add("distance_trace.png"));
  if (!fuzzy.empty()) {
    PlotEpisodesPerArm(per_iteration, fuzzy, hand_coded, episodes,
                       add("episodes_per_strategy_fuzzy.png"));
  }
  if (!normal.empty()) {
    PlotEpisodesPerArm(per_iteration, normal, hand_coded, episodes,
                       add("episodes_per_strategy_normal.png"));
  }
  std::vector<std::string> with_refs = fuzzy;
  for (const auto& r : refs) {
    if (r != "random") with_refs.push_back(r);
  }
  PlotEpisodeIntervals(arrival, distance, with_refs, add("episode_intervals_fuzzy.png"));
  if (!normal.empty()) {
    std::vector<std::string> n = normal;
    for (const auto& r : refs) {
      if (r != "random") n.push_back(r);
    }
    PlotEpisodeIntervals(arrival, distance, n, add("episode_intervals_normal.png"));
  }
  PlotPolicy(policy, add("policy.png"));
  const auto agent_scores = csv_dir / "agent_scores.csv";
  if (std::filesystem::exists(agent_scores) && !fuzzy.empty()) {
    PlotAgentScores(agent_scores, fuzzy, add("agent_scores_fuzzy.png"));
  }
  return written;
}

void PlotRunEpisodes(const std::filesystem::path& episodes_csv, const std::filesystem::path& png) {
  RequireFile(episodes_csv, png);
  // Columns: 1 episode, 4 arrived, 5 arrival_iteration, 6 iterations, 7 mean distance,
  // 9 agent_id, 13 score, 14 weight. Episode-level values come from each episode's first row.
  std::ostringstream episodes;  // episode, arrival (or NaN), iterations if no arrival, distance
  std::map<int, std::ostringstream> agents;  // agent id -> episode, score, weight
  std::ifstream in(episodes_csv);
  std::string line;
  int last_episode = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("episode,", 0) == 0) continue;
    std::vector<std::string> c;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) c.push_back(cell);
    if (c.size() < 14) {
      throw std::runtime_error(png.string() + ": " + episodes_csv.string() +
                               ": a row has fewer than 14 columns");
    }
    const int episode = std::stoi(c[0]);
    if (episode != last_episode) {
      const bool arrived = c[3] == "1";
      episodes << episode << " " << (arrived ? c[4] : "NaN") << " " << (arrived ? "NaN" : c[5])
               << " " << c[6] << "\n";
      last_episode = episode;
    }
    agents[std::stoi(c[8])] << episode << " " << c[12] << " " << c[13] << "\n";
  }
  if (agents.empty()) {
    throw std::runtime_error(png.string() + ": " + episodes_csv.string() + " has no rows");
  }
  std::ostringstream s;
  s << Header(png, 1200, 420, episodes_csv) << "set datafile separator whitespace\n"
    << "$episodes << EOD\n"
    << episodes.str() << "EOD\n";
  for (auto& [id, rows] : agents) s << "$agent" << id << " << EOD\n" << rows.str() << "EOD\n";
  s << "set key off\nset multiplot layout 1,3\n"
    << "set xlabel 'episode'\nset xtics 1\nset offsets 0.3,0.3,0,0\n"
    << "set title 'arrival iteration (open circle: no arrival)'\nset ylabel 'iteration'\n"
    << "plot $episodes using 1:2 with linespoints pt 7 lc rgb '" << Colour(0)
    << "', $episodes using 1:3 with points pt 6 ps 1.5 lc rgb '" << Colour(1) << "'\n"
    << "set title 'mean insect-goal distance'\nset ylabel 'mm'\n"
    << "plot $episodes using 1:4 with linespoints pt 7 lc rgb '" << Colour(0) << "'\n"
    << "set title 'expertise score (solid), merge weight (dashed)'\n"
    << "set ylabel ''\nset yrange [0:1.05]\nset key outside right font ',8'\nplot ";
  std::size_t k = 0;
  for (const auto& entry : agents) {
    const int id = entry.first;
    s << (k ? ", " : "") << "$agent" << id << " using 1:2 with linespoints pt 7 lc rgb '"
      << Colour(k + 1) << "' title 'agent " << id << "', $agent" << id
      << " using 1:3 with lines dt 2 lc rgb '" << Colour(k + 1) << "' notitle";
    ++k;
  }
  s << "\nunset multiplot\n";
  RunGnuplot(s.str(), png);
}

}  // namespace brids::plots
