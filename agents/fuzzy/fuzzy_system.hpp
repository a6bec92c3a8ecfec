// A fuzzy inference system loaded from a MATLAB .fis data file with fuzzylite 6.0.
//
// BRIDS ships two: deploy/fuzzy/reward.fis (thesis table 3.1; inputs delta_distance, angle,
// distance -> reward in [-1, 1]) and deploy/fuzzy/expertise.fis (table 3.2; inputs avg_reward,
// positive_fraction, abs_avg_reward -> score in [0, 1]). A user edits a rule or a membership
// function in the file and reruns; nothing is compiled in. For the hot path, compile a loaded
// system into a brids::fuzzy::CompiledFis (compiled_fis.hpp), which gives the same answer.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl/config/config_loader.hpp"

namespace fl {
class Engine;
}

namespace brids::fuzzy {

// Every error of this library: the message starts with the .fis path and names the line, the
// term or the input where it can. A .fis is part of a node's configuration, so a FuzzyError is
// a config::ConfigError: every node exits 2 on a bad .fis (dds::RunNode), as on any bad input,
// and its message has unprintable bytes escaped (\xNN) like every configuration error.
class FuzzyError : public config::ConfigError {
 public:
  using ConfigError::ConfigError;
};

class FuzzySystem {
 public:
  // Loads a MATLAB .fis with fl::FisImporter and checks it: exactly one output, at least one
  // input, at least one rule, every rule parsed and referring to existing terms, a finite
  // default for the output, finite input and output ranges (min < max), every variable with at
  // least one term. Throws FuzzyError("<path>: <what>"), naming the line (<path>:<line>: ...)
  // where fuzzylite rejects one, or the rule / variable / term otherwise.
  static FuzzySystem Load(const std::filesystem::path& fis_file);

  // Deep copies: each copy owns its own fuzzylite engine.
  FuzzySystem(const FuzzySystem& other);
  FuzzySystem& operator=(const FuzzySystem& other);
  FuzzySystem(FuzzySystem&& other) noexcept;
  FuzzySystem& operator=(FuzzySystem&& other) noexcept;
  ~FuzzySystem();

  std::size_t input_count() const;
  // Name, minimum and maximum of input 'i' (in file order); 'i' < input_count(), else
  // FuzzyError.
  const std::string& input_name(std::size_t i) const;
  double input_min(std::size_t i) const;
  double input_max(std::size_t i) const;
  const std::string& output_name() const;
  double output_min() const;
  double output_max() const;
  // The value returned when no rule fires (the file's Default=).
  double output_default() const;
  std::size_t rule_count() const;
  const std::filesystem::path& file() const;

  // Mamdani inference with fuzzylite. 'inputs' are in file order. Throws FuzzyError naming the
  // input if a value is NaN or infinite, or if inputs.size() != input_count(). Values outside
  // an input's range are clamped to it. Returns a finite value in [output_min, output_max]:
  // the documented default (output_default()) when no rule fires. Not thread-safe (fuzzylite
  // engines are not re-entrant): copy one per thread.
  double Evaluate(std::span<const double> inputs) const;

  // Sets the resolution (number of samples) of the output's integral defuzzifier; fuzzylite's
  // default is 100. Throws FuzzyError if 'resolution' < 1 or the defuzzifier is not integral.
  void SetResolution(int resolution);
  int resolution() const;

  // The loaded engine, for the compiled evaluator and for inspection.
  const fl::Engine& engine() const;

 private:
  FuzzySystem();
  void CacheMetadata();

  std::filesystem::path file_;
  std::unique_ptr<fl::Engine> engine_;
  std::vector<std::string> input_names_;
  std::string output_name_;
  std::size_t rule_count_ = 0;
};

namespace detail {
// Throws the FuzzyError that FuzzySystem::Evaluate and CompiledFis::Evaluate give for 'inputs'
// (wrong count, or the first NaN / infinite value, named by 'names'). Call it only when the
// inputs are bad.
[[noreturn]] void ThrowBadInputs(const std::string& file, std::span<const std::string> names,
                                 std::span<const double> inputs);
}  // namespace detail

}  // namespace brids::fuzzy
