#include "coordinator/episode_report.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace brids::coordinator {

namespace {

// A CSV text cell: quoted, with inner quotes doubled.
std::string CsvText(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A JSON string literal.
std::string JsonText(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(c));
      out += b;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// "3 (its reason); 4 (its reason)": the absent agents of 'e' with their reasons.
std::string AbsentWithReasons(const EpisodeRecord& e) {
  std::string out;
  for (std::size_t k = 0; k < e.absent_agent_ids.size(); ++k) {
    out += (k ? "; " : "") + std::to_string(e.absent_agent_ids[k]);
    if (k < e.absent_reasons.size() && !e.absent_reasons[k].empty()) {
      out += " (" + e.absent_reasons[k] + ")";
    }
  }
  return out;
}

}  // namespace

Provenance Provenance::Of(const std::string& config_file, std::uint64_t seed,
                          const std::vector<std::string>& overrides) {
  const char* commit = std::getenv("BRIDS_COMMIT");
  return {config_file, commit != nullptr && *commit != '\0' ? commit : "unknown", seed, overrides};
}

void PrintEpisodeTable(std::ostream& out, const std::vector<EpisodeRecord>& episodes,
                       std::uint32_t iterations_cap) {
  if (episodes.empty()) return;
  // A column per learner that took part in any episode; "absent" where one did not.
  std::set<std::uint32_t> ids;
  for (const auto& e : episodes) {
    for (const auto& a : e.agents) ids.insert(a.agent_id);
    ids.insert(e.absent_agent_ids.begin(), e.absent_agent_ids.end());
  }
  out << "episode  arrival  mean dist (mm)";
  for (auto id : ids) out << "  agent " << id << " score/weight";
  out << "\n";
  for (const auto& e : episodes) {
    std::ostringstream arrival;
    if (e.arrival_iteration) {
      arrival << *e.arrival_iteration;
    } else {
      arrival << ">" << iterations_cap;
    }
    out << std::setw(7) << e.episode << "  " << std::setw(7) << arrival.str() << "  "
        << std::setw(14) << std::fixed << std::setprecision(1) << e.mean_goal_distance_mm;
    for (auto id : ids) {
      std::ostringstream cell;
      const auto a = std::find_if(e.agents.begin(), e.agents.end(),
                                  [&](const AgentOutcome& o) { return o.agent_id == id; });
      if (a != e.agents.end()) {
        cell << std::fixed << std::setprecision(3) << a->score << " / " << a->weight;
      } else {
        cell << "absent";
      }
      out << "  " << std::setw(20) << cell.str();
    }
    out << "\n";
  }
  out.unsetf(std::ios::fixed);
  // What the columns do not say: who was absent, and which episodes ran again.
  for (const auto& e : episodes) {
    if (e.absent_agent_ids.empty() && e.interrupted_attempts == 0) continue;
    out << "episode " << e.episode << ":";
    if (!e.absent_agent_ids.empty()) {
      out << " absent agents";
      for (std::size_t k = 0; k < e.absent_agent_ids.size(); ++k) {
        out << (k ? ", " : " ") << e.absent_agent_ids[k];
      }
      std::string why;
      for (std::size_t k = 0; k < e.absent_reasons.size() && k < e.absent_agent_ids.size(); ++k) {
        if (e.absent_reasons[k].empty()) continue;
        why += (why.empty() ? "" : "; ") +
               ("agent " + std::to_string(e.absent_agent_ids[k]) + ": " + e.absent_reasons[k]);
      }
      if (!why.empty()) out << " (" << why << ")";
      if (e.interrupted_attempts > 0) out << ";";
    }
    if (e.interrupted_attempts > 0) {
      out << " interrupted " << e.interrupted_attempts
          << (e.interrupted_attempts == 1 ? " time" : " times")
          << " (simulator lost) and run again from its start";
    }
    out << "\n";
  }
}

void WriteEpisodeCsv(const std::filesystem::path& file, const Provenance& p,
                     const std::vector<EpisodeRecord>& episodes) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  out << "# brids episodes\n# config=" << p.config_file << "\n# commit=" << p.commit
      << "\n# seed=" << p.seed << "\n";
  for (const auto& o : p.overrides) out << "# override=" << o << "\n";
  out << "episode,episode_seed,strategy,arrived,arrival_iteration,iterations,mean_goal_distance_mm,"
         "shared,agent_id,avg_reward,positive_fraction,abs_avg_reward,score,weight,"
         "interrupted_attempts,unobserved_frames,remark,absent_agents\n";
  out << std::setprecision(10);
  for (const auto& e : episodes) {
    for (const auto& a : e.agents) {
      out << e.episode << "," << e.seed << "," << e.strategy << "," << (e.arrival_iteration ? 1 : 0)
          << "," << (e.arrival_iteration ? std::to_string(*e.arrival_iteration) : "") << ","
          << e.iterations << "," << e.mean_goal_distance_mm << "," << (e.shared ? 1 : 0) << ","
          << a.agent_id << "," << a.stats.average_reward() << "," << a.stats.positive_fraction()
          << "," << a.stats.abs_average_reward() << "," << a.score << "," << a.weight << ","
          << e.interrupted_attempts << "," << a.unobserved_frames << "," << CsvText(a.remark) << ","
          << CsvText(AbsentWithReasons(e)) << "\n";
    }
  }
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

std::string EpisodesJson(const Provenance& p, const std::vector<EpisodeRecord>& episodes) {
  std::ostringstream j;
  j << std::setprecision(10) << "{\"config\":\"" << p.config_file << "\",\"commit\":\"" << p.commit
    << "\",\"seed\":" << p.seed << ",\"episodes\":[";
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const auto& e = episodes[i];
    j << (i ? "," : "") << "{\"episode\":" << e.episode << ",\"arrival_iteration\":"
      << (e.arrival_iteration ? std::to_string(*e.arrival_iteration) : "null")
      << ",\"mean_goal_distance_mm\":" << e.mean_goal_distance_mm << ",\"agents\":[";
    for (std::size_t k = 0; k < e.agents.size(); ++k) {
      j << (k ? "," : "") << "{\"id\":" << e.agents[k].agent_id
        << ",\"score\":" << e.agents[k].score << ",\"weight\":" << e.agents[k].weight
        << ",\"unobserved_frames\":" << e.agents[k].unobserved_frames
        << ",\"remark\":" << JsonText(e.agents[k].remark) << "}";
    }
    j << "],\"absent\":[";
    for (std::size_t k = 0; k < e.absent_agent_ids.size(); ++k) {
      j << (k ? "," : "") << e.absent_agent_ids[k];
    }
    j << "],\"interrupted_attempts\":" << e.interrupted_attempts << ",\"absent_reasons\":[";
    for (std::size_t k = 0; k < e.absent_reasons.size(); ++k) {
      j << (k ? "," : "") << JsonText(e.absent_reasons[k]);
    }
    j << "]}";
  }
  j << "]}";
  return j.str();
}

}  // namespace brids::coordinator
