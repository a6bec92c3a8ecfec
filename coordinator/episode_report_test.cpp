// The printed per-episode table, the CSV and the JSON say who was absent and which episodes
// ran again after the simulator was lost.
#include "coordinator/episode_report.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace brids::coordinator {
namespace {

std::vector<EpisodeRecord> ThreeEpisodes() {
  std::vector<EpisodeRecord> episodes(3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EpisodeRecord& e = episodes[i];
    e.episode = i + 1;
    e.seed = 100 + i;
    e.strategy = "score_weighted";
    e.iterations = 500;
    e.mean_goal_distance_mm = 300.0 + i;
    for (std::uint32_t id : {1u, 2u, 3u}) {
      if (i == 1 && id != 2) continue;  // episode 2: agents 1 and 3 absent
      e.agents.push_back({id, {}, 0.5, 1.0});
    }
  }
  episodes[0].arrival_iteration = 255;
  episodes[1].absent_agent_ids = {1, 3};
  episodes[1].absent_reasons = {"no observation: robot 1 was \"lost\"", "its process is gone"};
  episodes[1].agents[0].unobserved_frames = 7;
  episodes[1].agents[0].remark = "robot 2 was not observed on 7 of 500 frames";
  episodes[2].interrupted_attempts = 2;
  return episodes;
}

TEST(EpisodeReport, TableNamesAbsentAgentsAndInterruptedEpisodes) {
  std::ostringstream out;
  PrintEpisodeTable(out, ThreeEpisodes(), 500);
  const std::string table = out.str();
  EXPECT_NE(table.find("episode 2: absent agents 1, 3 (agent 1: no observation: robot 1 was "
                       "\"lost\"; agent 3: its process is gone)\n"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("episode 3: interrupted 2 times (simulator lost) and run again from its "
                       "start\n"),
            std::string::npos)
      << table;
  EXPECT_EQ(table.find("episode 1:"), std::string::npos) << table;  // nothing to say
}

TEST(EpisodeReport, CsvAndJsonCarryInterruptedAttempts) {
  const Provenance p{"x.pbtxt", "c0ffee", 1, {}};
  const std::string json = EpisodesJson(p, ThreeEpisodes());
  EXPECT_NE(json.find("\"absent\":[1,3],\"interrupted_attempts\":0,\"absent_reasons\":[\"no "
                      "observation: robot 1 was \\\"lost\\\"\",\"its process is gone\"]"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"absent\":[],\"interrupted_attempts\":2,\"absent_reasons\":[]"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"unobserved_frames\":7,\"remark\":\"robot 2 was not observed on 7 of 500 "
                      "frames\"}"),
            std::string::npos)
      << json;

  const auto file = std::filesystem::path(::testing::TempDir()) / "episode_report_test.csv";
  WriteEpisodeCsv(file, p, ThreeEpisodes());
  std::ifstream in(file);
  std::string line, header, last, episode2;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) header = line;
    if (line.starts_with("2,")) episode2 = line;
    last = line;
  }
  EXPECT_TRUE(
      header.ends_with(",weight,interrupted_attempts,unobserved_frames,remark,absent_agents"))
      << header;
  EXPECT_TRUE(last.ends_with(",2,0,\"\",\"\"")) << last;  // episode 3, agent 3
  EXPECT_TRUE(
      episode2.ends_with(",0,7,\"robot 2 was not observed on 7 of 500 frames\",\"1 (no "
                         "observation: robot 1 was \"\"lost\"\"); 3 (its process is "
                         "gone)\""))
      << episode2;
}

}  // namespace
}  // namespace brids::coordinator
