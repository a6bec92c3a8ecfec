#include "agents/fuzzy/fis_cache.hpp"

#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "idl/core/file_bytes.hpp"

namespace brids::fuzzy {

SharedFis LoadShared(const std::filesystem::path& fis_file, bool compiled) {
  static std::mutex mutex;
  static std::map<std::pair<std::filesystem::path, std::string>, SharedFis> cache;
  // Keyed by content too: a file changed on disk is loaded again. (Unreadable: Load says so.)
  auto key = std::make_pair(fis_file, ReadFileBytes(fis_file).value_or(""));
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(key);
  if (it == cache.end()) {
    auto system = std::make_shared<const FuzzySystem>(FuzzySystem::Load(fis_file));
    it = cache.emplace(std::move(key), SharedFis{std::move(system), nullptr}).first;
  }
  if (compiled && !it->second.compiled) {
    it->second.compiled =
        std::make_shared<const CompiledFis>(CompiledFis::Compile(*it->second.system));
  }
  return it->second;
}

}  // namespace brids::fuzzy
