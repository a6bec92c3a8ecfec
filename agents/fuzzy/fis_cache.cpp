#include "agents/fuzzy/fis_cache.hpp"

#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>

namespace brids::fuzzy {
namespace {

std::string FileContent(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

}  // namespace

SharedFis LoadShared(const std::filesystem::path& fis_file, bool compiled) {
  static std::mutex mutex;
  static std::map<std::pair<std::filesystem::path, std::string>, SharedFis> cache;
  auto key = std::make_pair(fis_file, FileContent(fis_file));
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
