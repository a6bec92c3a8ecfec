// Reading a whole file: the one place that does it. The caller names the error (a config
// error, a fuzzy-system error, a log error) with its own context, so this only says whether
// the file could be read.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace brids {

// The bytes of 'path' (binary, unchanged), or nullopt if it cannot be opened or read (a
// missing file, no permission, a directory).
std::optional<std::string> ReadFileBytes(const std::filesystem::path& path);

}  // namespace brids
