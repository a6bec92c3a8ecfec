// Fuzz target: loading a fuzzy system from a .fis file (fuzzylite's FIS importer plus BRIDS's
// checks) and, when it loads, compiling and evaluating it. The bytes become the file through
// an in-memory file (memfd), so nothing touches the disk. Invariants: a file either loads or
// is rejected with a FuzzyError naming the file; a loaded system answers finite values inside
// its output range, from fuzzylite and from the compiled evaluator alike.
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "agents/fuzzy/compiled_fis.hpp"
#include "agents/fuzzy/fuzzy_system.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using brids::fuzz::Require;

namespace {
bool InRange(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo - 1e-9 && v <= hi + 1e-9;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = memfd_create("fuzz.fis", 0);
  Require(fd >= 0, "memfd_create works");
  const bool written = write(fd, data, size) == static_cast<ssize_t>(size);
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  try {
    Require(written, "the whole input is written");
    const auto system = brids::fuzzy::FuzzySystem::Load(path);
    std::vector<double> mid;
    for (std::size_t i = 0; i < system.input_count(); ++i) {
      mid.push_back(0.5 * (system.input_min(i) + system.input_max(i)));
    }
    const double lo = system.output_min();
    const double hi = system.output_max();
    Require(InRange(system.Evaluate(mid), lo, hi), "fuzzylite answers inside the output range");
    try {
      const auto compiled = brids::fuzzy::CompiledFis::Compile(system);
      Require(InRange(compiled.Evaluate(mid), lo, hi), "compiled answer inside the output range");
    } catch (const brids::fuzzy::FuzzyError&) {
      // A system outside the compiled evaluator's supported subset: rejected, named.
    }
  } catch (const brids::fuzzy::FuzzyError& e) {
    Require(std::string(e.what()).rfind(path, 0) == 0, "a FIS error names the file");
  }
  close(fd);
  return 0;
}
