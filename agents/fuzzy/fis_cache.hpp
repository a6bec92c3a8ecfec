// A .fis file loaded, checked and (when asked) compiled once per file content, shared by every
// user in the process: a study builds thousands of learners and coordinators from the same two
// files, and parsing them with fuzzylite took ~40 % (reward) and ~15 % (expertise) of the
// training time. Keyed by path and content, so an edited file is loaded again.
#pragma once

#include <filesystem>
#include <memory>

#include "agents/fuzzy/compiled_fis.hpp"
#include "agents/fuzzy/fuzzy_system.hpp"

namespace brids::fuzzy {

struct SharedFis {
  // The loaded system. fuzzylite engines are not re-entrant: copy it to evaluate
  // (FuzzySystem's copy is deep), never call Evaluate on the shared one.
  std::shared_ptr<const FuzzySystem> system;
  // Its compiled evaluator (const and thread-safe); set when 'compiled' was asked for (this
  // call or an earlier one), else null.
  std::shared_ptr<const CompiledFis> compiled;
};

// Thread-safe. Throws FuzzyError as FuzzySystem::Load and CompiledFis::Compile do (a failed
// load is not cached: the next call tries again).
SharedFis LoadShared(const std::filesystem::path& fis_file, bool compiled);

}  // namespace brids::fuzzy
