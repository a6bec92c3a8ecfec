#include "idl/record/durable_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace brids::record {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("brids_durable_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

TEST(CheckFrame, GoodFramesReadBackInOrder) {
  const std::string data = FrameBytes("first") + FrameBytes("") + FrameBytes("third");
  std::string payload, why;
  std::uint64_t at = 0, next = 0;
  std::vector<std::string> got;
  while (CheckFrame(data, at, payload, next, why) == FrameResult::kOk) {
    got.push_back(payload);
    at = next;
  }
  EXPECT_EQ(got, (std::vector<std::string>{"first", "", "third"}));
  EXPECT_EQ(CheckFrame(data, at, payload, next, why), FrameResult::kEnd);
}

TEST(CheckFrame, TornFrameIsTornAtEveryCut) {
  const std::string whole = FrameBytes("one") + FrameBytes("a longer second payload");
  const std::uint64_t second = kFrameHeaderBytes + 3;
  for (std::uint64_t cut = second + 1; cut < whole.size(); ++cut) {
    std::string payload, why;
    std::uint64_t next = 0;
    EXPECT_EQ(CheckFrame(std::string_view(whole).substr(0, cut), second, payload, next, why),
              FrameResult::kTorn)
        << "cut at " << cut;
    EXPECT_NE(why.find("torn"), std::string::npos) << why;
  }
}

TEST(CheckFrame, FlippedByteIsBadAndResyncFindsTheNextFrame) {
  std::string data = FrameBytes("one") + FrameBytes("two") + FrameBytes("three");
  const std::uint64_t second = kFrameHeaderBytes + 3;
  data[second + kFrameHeaderBytes] ^= 0x20;  // 't' of "two"
  std::string payload, why;
  std::uint64_t next = 0;
  EXPECT_EQ(CheckFrame(data, second, payload, next, why), FrameResult::kBad);
  EXPECT_EQ(why, "CRC mismatch");
  const std::uint64_t third = ResyncFrame(data, second + 1);
  EXPECT_EQ(third, second + kFrameHeaderBytes + 3);
  ASSERT_EQ(CheckFrame(data, third, payload, next, why), FrameResult::kOk);
  EXPECT_EQ(payload, "three");
  EXPECT_EQ(ResyncFrame(data, third + 1), data.size());
}

TEST(WriteFileAtomically, ReplacesTheWholeFileAndLeavesNoTemporary) {
  const fs::path f = Scratch("atomic/file.bin");
  WriteFileAtomically(f, "old contents, longer");
  WriteFileAtomically(f, "new");
  EXPECT_EQ(ReadWholeFile(f), "new");
  EXPECT_FALSE(fs::exists(f.string() + ".tmp"));
}

TEST(WriteFileAtomically, UnwritableDirectoryThrowsNamingTheFile) {
  const fs::path blocker = Scratch("not_a_dir");
  WriteFileAtomically(blocker, "x");
  try {
    WriteFileAtomically(blocker / "f", "y");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((blocker / "f").string()), std::string::npos) << e.what();
  }
}

TEST(AppendDurably, AppendsToWhatIsThere) {
  const fs::path f = Scratch("append.log");
  fs::remove(f);
  AppendDurably(f, "ab");
  AppendDurably(f, "cd");
  EXPECT_EQ(ReadWholeFile(f), "abcd");
  EXPECT_THROW(ReadWholeFile(Scratch("missing")), std::runtime_error);
}

}  // namespace
}  // namespace brids::record
