#include "agents/fuzzy/fuzzy_system.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "agents/fuzzy/fis_text.hpp"
#include "idl/core/file_bytes.hpp"

namespace brids::fuzzy {
namespace {

using detail::Significant;

// The first line of a fuzzylite message (fuzzylite appends "{at file::function() [line]}").
std::string FirstLine(const std::string& message) {
  std::string line = message.substr(0, message.find('\n'));
  if (const auto at = line.find(" {at "); at != std::string::npos) line.erase(at);
  return line;
}

std::unique_ptr<fl::Engine> Import(const std::string& text) {
  fl::FisImporter importer;
  return std::unique_ptr<fl::Engine>(importer.fromString(text));
}

// The 1-based line at which importing 'lines' first fails: the shortest failing prefix. The
// importer checks each line as it reads it and configures the engine at the end, so the first
// failing prefix ends at the offending line. 0 if every prefix imports.
std::size_t FailingLine(const std::vector<std::string>& lines) {
  std::string prefix;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    prefix += lines[i];
    prefix += '\n';
    if (Significant(lines[i]).empty()) continue;
    try {
      Import(prefix);
    } catch (const std::exception&) {
      return i + 1;
    }
  }
  return 0;
}

}  // namespace

FuzzySystem::FuzzySystem() = default;
FuzzySystem::~FuzzySystem() = default;
FuzzySystem::FuzzySystem(FuzzySystem&& other) noexcept = default;
FuzzySystem& FuzzySystem::operator=(FuzzySystem&& other) noexcept = default;

FuzzySystem::FuzzySystem(const FuzzySystem& other)
    : file_(other.file_),
      engine_(other.engine_ ? other.engine_->clone() : nullptr),
      input_names_(other.input_names_),
      output_name_(other.output_name_),
      rule_count_(other.rule_count_) {}

FuzzySystem& FuzzySystem::operator=(const FuzzySystem& other) {
  if (this != &other) {
    FuzzySystem copy(other);
    *this = std::move(copy);
  }
  return *this;
}

FuzzySystem FuzzySystem::Load(const std::filesystem::path& fis_file) {
  const std::string where = fis_file.string();
  const std::optional<std::string> read = ReadFileBytes(fis_file);
  if (!read) throw FuzzyError(where + ": cannot open the fuzzy system file");
  const std::string& text = *read;
  const std::vector<std::string> lines = detail::SplitLines(text);

  FuzzySystem system;
  system.file_ = fis_file;
  try {
    system.engine_ = Import(text);
  } catch (const std::exception& e) {
    const std::string what = FirstLine(e.what());
    const std::size_t line = FailingLine(lines);
    if (line > 0) {
      throw FuzzyError(where + ":" + std::to_string(line) + ": " + what + " (in <" +
                       Significant(lines[line - 1]) + ">)");
    }
    throw FuzzyError(where + ": " + what);
  }
  fl::Engine& engine = *system.engine_;

  if (engine.numberOfOutputVariables() != 1) {
    throw FuzzyError(where + ": expected exactly one [Output] variable, found " +
                     std::to_string(engine.numberOfOutputVariables()));
  }
  if (engine.numberOfInputVariables() == 0) {
    throw FuzzyError(where + ": no [Input] variable");
  }
  // What fuzzylite does not check: the declared counts against what the file holds, control
  // bytes, names it would change.
  detail::CheckFisText(where, lines);
  auto check_variable = [&](const fl::Variable& v, const std::string& kind) {
    if (v.getName().empty()) throw FuzzyError(where + ": " + kind + " without a Name");
    if (!std::isfinite(v.getMinimum()) || !std::isfinite(v.getMaximum()) ||
        !(v.getMinimum() < v.getMaximum())) {
      throw FuzzyError(where + ": " + kind + " '" + v.getName() +
                       "' needs a finite Range=[min max] with min < max");
    }
    if (v.numberOfTerms() == 0) {
      throw FuzzyError(where + ": " + kind + " '" + v.getName() + "' has no MF (term)");
    }
    for (const fl::Term* term : v.terms()) {
      const double mid = 0.5 * (v.getMinimum() + v.getMaximum());
      if (std::isnan(term->membership(mid)) || std::isnan(term->membership(v.getMinimum()))) {
        throw FuzzyError(where + ": term '" + term->getName() + "' of " + kind + " '" +
                         v.getName() + "' has invalid parameters (" + term->parameters() + ")");
      }
    }
  };
  for (std::size_t i = 0; i < engine.numberOfInputVariables(); ++i) {
    check_variable(*engine.getInputVariable(i), "input");
  }
  const fl::OutputVariable& output = *engine.getOutputVariable(0);
  check_variable(output, "output");
  if (!std::isfinite(output.getDefaultValue())) {
    throw FuzzyError(where + ": output '" + output.getName() +
                     "' needs a finite Default= (the value when no rule fires); fuzzylite's "
                     "default is NaN");
  }
  if (output.getDefaultValue() < output.getMinimum() ||
      output.getDefaultValue() > output.getMaximum()) {
    throw FuzzyError(where + ": output '" + output.getName() + "' Default= " +
                     fl::Op::str(output.getDefaultValue()) + " lies outside its Range");
  }
  if (output.getDefuzzifier() == nullptr) {
    throw FuzzyError(where + ": no DefuzzMethod in [System]");
  }

  const std::vector<std::size_t> rule_lines = detail::RuleLines(lines);
  std::size_t rule_index = 0;
  for (std::size_t b = 0; b < engine.numberOfRuleBlocks(); ++b) {
    const fl::RuleBlock& block = *engine.getRuleBlock(b);
    for (std::size_t r = 0; r < block.numberOfRules(); ++r, ++rule_index) {
      const fl::Rule& rule = *block.getRule(r);
      if (!rule.isLoaded()) {
        const std::string at = rule_index < rule_lines.size()
                                   ? ":" + std::to_string(rule_lines[rule_index])
                                   : std::string{};
        throw FuzzyError(
            where + at + ": rule " + std::to_string(rule_index + 1) +
            " does not parse or refers to an unknown variable or term: " + rule.getText());
      }
    }
  }
  if (rule_index == 0) {
    throw FuzzyError(where + ": no rules (a [Rules] section with at least one rule is needed)");
  }
  if (std::string status; !engine.isReady(&status)) {
    throw FuzzyError(where + ": fuzzylite reports the engine not ready: " + FirstLine(status));
  }
  system.rule_count_ = rule_index;
  system.CacheMetadata();
  return system;
}

void FuzzySystem::CacheMetadata() {
  input_names_.clear();
  for (std::size_t i = 0; i < engine_->numberOfInputVariables(); ++i) {
    input_names_.push_back(engine_->getInputVariable(i)->getName());
  }
  output_name_ = engine_->getOutputVariable(0)->getName();
}

std::size_t FuzzySystem::input_count() const { return input_names_.size(); }

const std::string& FuzzySystem::input_name(std::size_t i) const {
  if (i >= input_names_.size()) {
    throw FuzzyError(file_.string() + ": no input #" + std::to_string(i + 1) + " (there are " +
                     std::to_string(input_names_.size()) + ")");
  }
  return input_names_[i];
}

double FuzzySystem::input_min(std::size_t i) const {
  input_name(i);
  return engine_->getInputVariable(i)->getMinimum();
}

double FuzzySystem::input_max(std::size_t i) const {
  input_name(i);
  return engine_->getInputVariable(i)->getMaximum();
}

const std::string& FuzzySystem::output_name() const { return output_name_; }
double FuzzySystem::output_min() const { return engine_->getOutputVariable(0)->getMinimum(); }
double FuzzySystem::output_max() const { return engine_->getOutputVariable(0)->getMaximum(); }
double FuzzySystem::output_default() const {
  return engine_->getOutputVariable(0)->getDefaultValue();
}
std::size_t FuzzySystem::rule_count() const { return rule_count_; }
const std::filesystem::path& FuzzySystem::file() const { return file_; }
const fl::Engine& FuzzySystem::engine() const { return *engine_; }

double FuzzySystem::Evaluate(std::span<const double> inputs) const {
  bool bad = inputs.size() != input_names_.size();
  for (std::size_t i = 0; !bad && i < inputs.size(); ++i) bad = !std::isfinite(inputs[i]);
  if (bad) detail::ThrowBadInputs(file_.string(), input_names_, inputs);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    fl::InputVariable& variable = *engine_->getInputVariable(i);
    variable.setValue(std::clamp(inputs[i], variable.getMinimum(), variable.getMaximum()));
  }
  engine_->process();
  const fl::OutputVariable& output = *engine_->getOutputVariable(0);
  const double value = output.getValue();
  // A fired rule whose clipped term has no area inside the range gives a NaN centroid: the
  // documented default then stands, as when no rule fires.
  if (!std::isfinite(value)) return output.getDefaultValue();
  return std::clamp(value, output.getMinimum(), output.getMaximum());
}

namespace detail {
void ThrowBadInputs(const std::string& file, std::span<const std::string> names,
                    std::span<const double> inputs) {
  if (inputs.size() != names.size()) {
    std::string list;
    for (const std::string& name : names) list += (list.empty() ? "" : ", ") + name;
    throw FuzzyError(file + ": expected " + std::to_string(names.size()) + " inputs (" + list +
                     "), got " + std::to_string(inputs.size()));
  }
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (!std::isfinite(inputs[i])) {
      throw FuzzyError(file + ": input '" + names[i] + "' (#" + std::to_string(i + 1) + ") is " +
                       (std::isnan(inputs[i]) ? "NaN" : "infinite"));
    }
  }
  throw FuzzyError(file + ": inputs rejected");
}
}  // namespace detail

void FuzzySystem::SetResolution(int resolution) {
  if (resolution < 1) {
    throw FuzzyError(file_.string() + ": defuzzifier resolution must be >= 1, got " +
                     std::to_string(resolution));
  }
  auto* integral =
      dynamic_cast<fl::IntegralDefuzzifier*>(engine_->getOutputVariable(0)->getDefuzzifier());
  if (integral == nullptr) {
    throw FuzzyError(file_.string() + ": the defuzzifier of output '" + output_name_ +
                     "' has no resolution (not an integral defuzzifier)");
  }
  integral->setResolution(resolution);
}

int FuzzySystem::resolution() const {
  const auto* integral =
      dynamic_cast<const fl::IntegralDefuzzifier*>(engine_->getOutputVariable(0)->getDefuzzifier());
  return integral == nullptr ? 0 : integral->getResolution();
}

}  // namespace brids::fuzzy
