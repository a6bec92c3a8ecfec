#include "agents/node/agent_ids.hpp"

#include <algorithm>
#include <charconv>
#include <stdexcept>

#include "idl/core/id_runs.hpp"

namespace brids::agents {
namespace {

[[noreturn]] void Fail(std::string_view text, std::string_view item, std::string_view why) {
  throw std::invalid_argument("\"" + std::string(text) + "\": \"" + std::string(item) + "\" " +
                              std::string(why) +
                              " (write ids and ranges such as 1-50 or 1,3,5-7).");
}

std::int32_t IdOf(std::string_view text, std::string_view item, std::string_view digits) {
  std::int32_t id = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
  if (digits.empty() || ec != std::errc{} || end != digits.data() + digits.size()) {
    Fail(text, item, "is not an id or a range of ids");
  }
  if (id < 1) Fail(text, item, "names an id below 1");
  return id;
}

}  // namespace

std::vector<std::int32_t> ParseAgentIds(std::string_view text) {
  std::vector<std::int32_t> ids;
  std::size_t at = 0;
  while (true) {
    const std::size_t comma = text.find(',', at);
    const std::string_view item =
        text.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at);
    const std::size_t dash = item.find('-');
    const std::int32_t first = IdOf(text, item, item.substr(0, dash));
    const std::int32_t last =
        dash == std::string_view::npos ? first : IdOf(text, item, item.substr(dash + 1));
    if (last < first) Fail(text, item, "ends below its start");
    for (std::int32_t id = first; id <= last; ++id) {
      if (std::find(ids.begin(), ids.end(), id) != ids.end()) Fail(text, item, "repeats an id");
      ids.push_back(id);
    }
    if (comma == std::string_view::npos) break;
    at = comma + 1;
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::string AgentIdsLabel(const std::vector<std::int32_t>& ids) { return IdRuns(ids); }

}  // namespace brids::agents
