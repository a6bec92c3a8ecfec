#include "idl/config/config_reference.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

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
  std::ifstream in(std::string(BRIDS_SOURCE_DIR) + "/docs/CONFIG.md");
  ASSERT_TRUE(in.good()) << "docs/CONFIG.md missing";
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(text.str() == ConfigReferenceMarkdown())
      << "docs/CONFIG.md is stale: run ./brids exec brids_config_reference > docs/CONFIG.md";
}

}  // namespace
}  // namespace brids::config
