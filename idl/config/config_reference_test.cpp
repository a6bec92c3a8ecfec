#include "idl/config/config_reference.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "idl/core/file_bytes.hpp"

namespace brids::config {
namespace {

TEST(ConfigReference, NamesEverySectionFieldDefaultAndRange) {
  const std::string md = ConfigReferenceMarkdown();
  EXPECT_NE(md.find("### `world.arena` — Arena"), std::string::npos) << md;
  EXPECT_NE(md.find("| `width_mm` |"), std::string::npos);
  EXPECT_NE(md.find("### `security` — Security"), std::string::npos);
  EXPECT_NE(md.find("| `strategy` | string | \"score_weighted\" |"), std::string::npos);
  EXPECT_NE(md.find("`Network.Profile`: `LOOPBACK`, `MULTI_MACHINE`"), std::string::npos);
}

// docs/CONFIG.md is the generated text: regenerate it with
//   ./brids exec brids_config_reference > docs/CONFIG.md
TEST(ConfigReference, CommittedFileIsInStepWithTheSchema) {
  const auto text = ReadFileBytes(std::filesystem::path(BRIDS_SOURCE_DIR) / "docs" / "CONFIG.md");
  ASSERT_TRUE(text.has_value()) << "docs/CONFIG.md missing";
  EXPECT_TRUE(*text == ConfigReferenceMarkdown())
      << "docs/CONFIG.md is stale: run ./brids exec brids_config_reference > docs/CONFIG.md";
}

}  // namespace
}  // namespace brids::config
