#include "idl/core/file_bytes.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

namespace brids {
namespace {

std::filesystem::path Scratch(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("brids_file_bytes_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

TEST(FileBytes, ReadsEveryByteUnchanged) {
  const std::string bytes("line\r\n\0binary\xff tail", 19);
  const auto f = Scratch("bytes");
  std::ofstream(f, std::ios::binary | std::ios::trunc) << bytes;
  EXPECT_EQ(ReadFileBytes(f), bytes);
  std::ofstream(f, std::ios::binary | std::ios::trunc);
  EXPECT_EQ(ReadFileBytes(f), "");  // an empty file is not an error
}

TEST(FileBytes, MissingFileOrDirectoryIsNullopt) {
  EXPECT_EQ(ReadFileBytes(Scratch("missing")), std::nullopt);
  EXPECT_EQ(ReadFileBytes(Scratch("")), std::nullopt);  // the scratch directory itself
}

}  // namespace
}  // namespace brids
