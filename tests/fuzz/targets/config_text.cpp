// Fuzz target: configuration loading (protobuf text format, schema checks, one override).
// Invariant: the input is either a valid configuration or rejected with a ConfigError whose
// message names the place (it starts with the file name); nothing else escapes.
#include <cstdint>
#include <string>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using brids::fuzz::Require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  // An optional first line "#set a.b=v" becomes an override, so overrides are fuzzed too.
  std::vector<std::string> overrides;
  if (all.rfind("#set ", 0) == 0) {
    const auto eol = all.find('\n');
    overrides.push_back(all.substr(5, eol == std::string::npos ? std::string::npos : eol - 5));
  }
  try {
    const auto loaded = brids::config::ParseConfig(all, "fuzz.pbtxt", overrides);
    // A configuration that loaded passes its own checks again.
    brids::config::CheckConfig(loaded.config, "fuzz.pbtxt");
  } catch (const brids::config::ConfigError& e) {
    const std::string what = e.what();
    Require(what.rfind("fuzz.pbtxt", 0) == 0 || what.rfind("override", 0) == 0 ||
                what.rfind("--set", 0) == 0,
            "a config error names the file or the override");
  }
  return 0;
}
