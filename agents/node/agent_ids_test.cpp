// --agent-ids lists: ids and ranges, every malformed form refused with the item named.
#include "agents/node/agent_ids.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace brids::agents {
namespace {

using Ids = std::vector<std::int32_t>;

TEST(AgentIds, IdsAndRanges) {
  EXPECT_EQ(ParseAgentIds("3"), (Ids{3}));
  EXPECT_EQ(ParseAgentIds("1-5"), (Ids{1, 2, 3, 4, 5}));
  EXPECT_EQ(ParseAgentIds("1,3,5-7"), (Ids{1, 3, 5, 6, 7}));
  EXPECT_EQ(ParseAgentIds("9,2-3"), (Ids{2, 3, 9}));  // ascending whatever the order given
  EXPECT_EQ(ParseAgentIds("4-4"), (Ids{4}));
  EXPECT_EQ(ParseAgentIds("1-50").size(), 50u);
}

TEST(AgentIds, MalformedListsNameTheItem) {
  const auto why = [](const char* text) {
    try {
      ParseAgentIds(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(why("1,x"),
            "\"1,x\": \"x\" is not an id or a range of ids (write ids and ranges such "
            "as 1-50 or 1,3,5-7).");
  EXPECT_NE(why("").find("\"\" is not an id"), std::string::npos);
  EXPECT_NE(why("1,,2").find("\"\" is not an id"), std::string::npos);
  EXPECT_NE(why("1-").find("\"1-\" is not an id"), std::string::npos);
  EXPECT_NE(why("-3").find("\"-3\" is not an id"), std::string::npos);
  EXPECT_NE(why("1-2-3").find("\"1-2-3\" is not an id"), std::string::npos);
  EXPECT_NE(why(" 1").find("is not an id"), std::string::npos);
  EXPECT_NE(why("0-2").find("\"0-2\" names an id below 1"), std::string::npos);
  EXPECT_NE(why("5-3").find("\"5-3\" ends below its start"), std::string::npos);
  EXPECT_NE(why("1-3,2").find("\"2\" repeats an id"), std::string::npos);
  EXPECT_NE(why("99999999999").find("is not an id"), std::string::npos);
}

TEST(AgentIds, LabelIsRunsWithoutCommas) {
  EXPECT_EQ(AgentIdsLabel({3}), "3");
  EXPECT_EQ(AgentIdsLabel({1, 2, 3}), "1-3");
  EXPECT_EQ(AgentIdsLabel({1, 3, 5, 6, 7}), "1+3+5-7");
  EXPECT_EQ(AgentIdsLabel(ParseAgentIds("10,1-2,4")), "1-2+4+10");
}

}  // namespace
}  // namespace brids::agents
