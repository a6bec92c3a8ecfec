#include "coordinator/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "idl/record/durable_file.hpp"

namespace brids::coordinator {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("brids_ckpt_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

const RunIdentity kRun{"deploy/config/sim_local.pbtxt", 1, "score_weighted", 3, 500, 5};

CheckpointedEpisode Episode(std::uint32_t n) {
  CheckpointedEpisode e;
  e.record.episode = n;
  e.record.seed = 1000 + n;
  e.record.strategy = "score_weighted";
  if (n % 2 == 1) e.record.arrival_iteration = 200 + n;
  e.record.iterations = 500;
  e.record.mean_goal_distance_mm = 300.25 + n;
  e.record.shared = true;
  for (std::uint32_t id : {1u, 3u}) {
    AgentOutcome a;
    a.agent_id = id;
    a.stats.iterations = 500;
    a.stats.sum_reward = 0.1 * id + n;
    a.stats.sum_abs_reward = 2.5 * id;
    a.stats.sum_positive = 1.5;
    a.stats.sum_negative = 0.25;
    a.stats.nonnegative = 400 + id;
    a.score = 0.9 / id;
    a.weight = id == 1 ? 0.75 : 0.25;
    a.unobserved_frames = id == 3 ? 12 : 0;
    a.remark = id == 3 ? "robot 3 was not observed on 12 of 500 frames" : "";
    e.record.agents.push_back(a);
  }
  e.record.absent_agent_ids = {2};
  e.record.absent_reasons = {"no statistics within 10.0 s of the final frame"};
  e.record.interrupted_attempts = 1;
  for (std::uint32_t target : {1u, 3u}) {
    MergedTable m;
    m.target_agent_id = target;
    m.source_ids = {1, 3};
    m.weights = {0.75, 0.25};
    m.values.resize(4, 2);
    for (Eigen::Index i = 0; i < m.values.size(); ++i) {
      m.values.data()[i] = 0.125 * static_cast<double>(i) - n;
    }
    e.merged.push_back(m);
  }
  return e;
}

void ExpectSame(const CheckpointedEpisode& a, const CheckpointedEpisode& b) {
  EXPECT_EQ(a.record.episode, b.record.episode);
  EXPECT_EQ(a.record.seed, b.record.seed);
  EXPECT_EQ(a.record.strategy, b.record.strategy);
  EXPECT_EQ(a.record.arrival_iteration, b.record.arrival_iteration);
  EXPECT_EQ(a.record.iterations, b.record.iterations);
  EXPECT_EQ(a.record.mean_goal_distance_mm, b.record.mean_goal_distance_mm);
  EXPECT_EQ(a.record.shared, b.record.shared);
  EXPECT_EQ(a.record.absent_agent_ids, b.record.absent_agent_ids);
  EXPECT_EQ(a.record.absent_reasons, b.record.absent_reasons);
  EXPECT_EQ(a.record.interrupted_attempts, b.record.interrupted_attempts);
  ASSERT_EQ(a.record.agents.size(), b.record.agents.size());
  for (std::size_t i = 0; i < a.record.agents.size(); ++i) {
    const AgentOutcome& x = a.record.agents[i];
    const AgentOutcome& y = b.record.agents[i];
    EXPECT_EQ(x.agent_id, y.agent_id);
    EXPECT_EQ(x.stats.iterations, y.stats.iterations);
    EXPECT_EQ(x.stats.sum_reward, y.stats.sum_reward);
    EXPECT_EQ(x.stats.sum_abs_reward, y.stats.sum_abs_reward);
    EXPECT_EQ(x.stats.sum_positive, y.stats.sum_positive);
    EXPECT_EQ(x.stats.sum_negative, y.stats.sum_negative);
    EXPECT_EQ(x.stats.nonnegative, y.stats.nonnegative);
    EXPECT_EQ(x.score, y.score);
    EXPECT_EQ(x.weight, y.weight);
    EXPECT_EQ(x.unobserved_frames, y.unobserved_frames);
    EXPECT_EQ(x.remark, y.remark);
  }
  ASSERT_EQ(a.merged.size(), b.merged.size());
  for (std::size_t i = 0; i < a.merged.size(); ++i) {
    EXPECT_EQ(a.merged[i].target_agent_id, b.merged[i].target_agent_id);
    EXPECT_EQ(a.merged[i].source_ids, b.merged[i].source_ids);
    EXPECT_EQ(a.merged[i].weights, b.merged[i].weights);
    EXPECT_EQ(a.merged[i].values, b.merged[i].values);
  }
}

// A checkpoint with episodes 1..n; returns the offset where episode n's record starts.
std::uint64_t Write(const fs::path& f, std::uint32_t n) {
  ResetCheckpoint(f);
  std::uint64_t last = 0;
  for (std::uint32_t e = 1; e <= n; ++e) {
    last = fs::file_size(f);
    AppendCheckpoint(f, kRun, Episode(e));
  }
  return last;
}

void Truncate(const fs::path& f, std::uint64_t size) { fs::resize_file(f, size); }

TEST(Checkpoint, EveryEpisodeReadsBackExactly) {
  const fs::path f = Scratch("round_trip.ckpt");
  Write(f, 3);
  std::vector<std::string> warned;
  const Checkpoint c = LoadCheckpoint(f, kRun, [&](const std::string& w) { warned.push_back(w); });
  EXPECT_TRUE(warned.empty());
  ASSERT_EQ(c.episodes.size(), 3u);
  for (std::uint32_t e = 1; e <= 3; ++e) ExpectSame(c.episodes[e - 1], Episode(e));
}

TEST(Checkpoint, MissingFileIsAnEmptyCheckpoint) {
  const Checkpoint c = LoadCheckpoint(Scratch("never_written.ckpt"), kRun);
  EXPECT_TRUE(c.episodes.empty());
  EXPECT_TRUE(c.warnings.empty());
}

TEST(Checkpoint, ResetStartsOver) {
  const fs::path f = Scratch("reset.ckpt");
  Write(f, 2);
  ResetCheckpoint(f);
  EXPECT_TRUE(LoadCheckpoint(f, kRun).episodes.empty());
}

// A kill mid-append leaves the last record torn, wherever the cut: it is skipped with a
// warning naming the file and its offset; the earlier episodes load.
TEST(Checkpoint, TornLastRecordIsSkippedWithAWarning) {
  const fs::path f = Scratch("torn.ckpt");
  const std::uint64_t last = Write(f, 3);
  const std::uint64_t size = fs::file_size(f);
  for (std::uint64_t cut : {last + 1, last + 7, last + record::kFrameHeaderBytes,
                            last + record::kFrameHeaderBytes + 9, size - 1}) {
    Write(f, 3);
    Truncate(f, cut);
    const Checkpoint c = LoadCheckpoint(f, kRun);
    ASSERT_EQ(c.episodes.size(), 2u) << "cut at " << cut;
    ExpectSame(c.episodes[1], Episode(2));
    ASSERT_EQ(c.warnings.size(), 1u) << "cut at " << cut;
    EXPECT_EQ(c.warnings[0].rfind(f.string() + ": offset " + std::to_string(last) + ": ", 0), 0u)
        << c.warnings[0];
    EXPECT_NE(c.warnings[0].find("torn"), std::string::npos) << c.warnings[0];
  }
}

TEST(Checkpoint, CorruptLastRecordIsSkippedWithAWarning) {
  const fs::path f = Scratch("corrupt.ckpt");
  const std::uint64_t last = Write(f, 3);
  std::string bytes = record::ReadWholeFile(f);
  bytes[last + record::kFrameHeaderBytes + 20] ^= 0x01;
  record::WriteFileAtomically(f, bytes);
  const Checkpoint c = LoadCheckpoint(f, kRun);
  ASSERT_EQ(c.episodes.size(), 2u);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(
      c.warnings[0].rfind(f.string() + ": offset " + std::to_string(last) + ": CRC mismatch", 0),
      0u)
      << c.warnings[0];
}

TEST(Checkpoint, RecordsOfAnotherRunOrOutOfOrderAreNotLoaded) {
  const fs::path f = Scratch("other_run.ckpt");
  Write(f, 1);
  RunIdentity other = kRun;
  other.seed = 2;
  AppendCheckpoint(f, other, Episode(2));
  AppendCheckpoint(f, kRun, Episode(3));  // episode 2 of this run is missing
  const Checkpoint c = LoadCheckpoint(f, kRun);
  ASSERT_EQ(c.episodes.size(), 1u);
  ASSERT_EQ(c.warnings.size(), 2u);
  EXPECT_NE(c.warnings[0].find("another run"), std::string::npos) << c.warnings[0];
  EXPECT_NE(c.warnings[1].find("episode 3 where episode 2 was due"), std::string::npos)
      << c.warnings[1];
}

TEST(Checkpoint, NotACheckpointLoadsNothing) {
  const fs::path f = Scratch("not_a_checkpoint.ckpt");
  record::WriteFileAtomically(f, "episode,seed\n1,2\n");
  const Checkpoint c = LoadCheckpoint(f, kRun);
  EXPECT_TRUE(c.episodes.empty());
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind(f.string() + ": offset 0: not a BRIDS coordinator checkpoint", 0),
            0u);
}

}  // namespace
}  // namespace brids::coordinator
