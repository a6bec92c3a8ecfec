#include "idl/core/id_runs.hpp"

namespace brids {

std::string IdRuns(const std::vector<std::int32_t>& ids) {
  std::string runs;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    runs += (runs.empty() ? "" : "+") + std::to_string(ids[i]);
    if (j > i) runs += "-" + std::to_string(ids[j]);
    i = j + 1;
  }
  return runs;
}

}  // namespace brids
