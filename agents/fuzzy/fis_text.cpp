#include "agents/fuzzy/fis_text.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <sstream>

#include "agents/fuzzy/fuzzy_system.hpp"

namespace brids::fuzzy::detail {
namespace {

constexpr const char* kBlanks = " \t\r";

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(kBlanks);
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(kBlanks) - first + 1);
}

// A character fuzzylite keeps in a name (fl::Op::validName).
bool NameChar(char c) {
  return c == '_' || c == '.' || std::isalnum(static_cast<unsigned char>(c)) != 0;
}

enum class Kind { kNone, kSystem, kInput, kOutput, kRules };

Kind KindOf(const std::string& significant) {
  if (StartsWith(significant, "[System]")) return Kind::kSystem;
  if (StartsWith(significant, "[Input")) return Kind::kInput;
  if (StartsWith(significant, "[Output")) return Kind::kOutput;
  if (StartsWith(significant, "[Rules]")) return Kind::kRules;
  return Kind::kNone;
}

// A "Key=value" line: the key, the value and the value's 1-based column in the file's line.
struct KeyValue {
  std::string key;
  std::string value;
  std::size_t value_col = 0;
  std::size_t value_offset = 0;  // 0-based, in the file's line
};

std::optional<KeyValue> SplitKeyValue(const std::string& line) {
  const std::string s = Significant(line);
  const auto eq = s.find('=');
  if (s.empty() || eq == std::string::npos) return std::nullopt;
  const std::size_t lead = line.find_first_not_of(kBlanks);
  KeyValue kv;
  kv.key = Trim(s.substr(0, eq));
  std::erase(kv.key, '\'');
  const std::string rest = s.substr(eq + 1);
  const std::size_t skip = std::min(rest.find_first_not_of(kBlanks), rest.size());
  kv.value = Trim(rest);
  kv.value_offset = lead + eq + 1 + skip;
  kv.value_col = kv.value_offset + 1;
  return kv;
}

// One declared count: where it is and its value.
struct Declared {
  std::size_t line = 0;
  std::size_t col = 0;
  std::string text;
};

// A [System], [Input<k>] or [Output<k>] section.
struct Section {
  Kind kind = Kind::kNone;
  std::string header;
  std::size_t line = 0;
  std::size_t terms = 0;  // MF<k>= lines
  std::optional<Declared> num_mfs;
};

[[noreturn]] void Fail(const std::string& where, std::size_t line, std::size_t col,
                       const std::string& what) {
  throw FuzzyError(where + ":" + std::to_string(line) + (col > 0 ? ":" + std::to_string(col) : "") +
                   ": " + what);
}

// The value of a count declaration, or a FuzzyError naming it.
std::size_t Count(const std::string& where, const std::string& section, const std::string& key,
                  const Declared& d) {
  const bool digits = !d.text.empty() && d.text.size() <= 9 &&
                      std::all_of(d.text.begin(), d.text.end(), [](char c) {
                        return std::isdigit(static_cast<unsigned char>(c));
                      });
  if (!digits) {
    Fail(where, d.line, d.col,
         section + " " + key + "=" + d.text + " is not a count (a non-negative integer)");
  }
  return static_cast<std::size_t>(std::stoul(d.text));
}

void CheckControlBytes(const std::string& where, const std::vector<std::string>& lines) {
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    for (std::size_t c = 0; c < l.size(); ++c) {
      const auto b = static_cast<unsigned char>(l[c]);
      const bool final_cr = b == '\r' && c + 1 == l.size();
      if ((b < 0x20 && b != '\t' && !final_cr) || b == 0x7f) {
        Fail(where, i + 1, c + 1,
             "a control byte " + std::string(1, static_cast<char>(b)) +
                 " in the file (a .fis is text)");
      }
    }
  }
}

// 'name' starts at 'offset' of 'line' (quotes and blanks around it allowed).
void CheckName(const std::string& where, std::size_t line_no, const std::string& line,
               std::size_t offset, std::size_t end, const std::string& what) {
  std::size_t first = offset;
  while (first < end && (line[first] == ' ' || line[first] == '\t' || line[first] == '\'')) ++first;
  std::size_t last = end;
  while (last > first && (line[last - 1] == ' ' || line[last - 1] == '\t' ||
                          line[last - 1] == '\'' || line[last - 1] == '\r')) {
    --last;
  }
  for (std::size_t c = first; c < last; ++c) {
    if (!NameChar(line[c])) {
      Fail(where, line_no, c + 1,
           what + " '" + line.substr(first, last - first) +
               "' holds a character fuzzylite drops from names (" + std::string(1, line[c]) +
               "): a name is letters, digits, '_' and '.'");
    }
  }
}

}  // namespace

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string Significant(const std::string& line) {
  std::string s = Trim(line.substr(0, std::min(line.find("//"), line.find('#'))));
  return !s.empty() && s.front() == '%' ? std::string{} : s;
}

std::vector<std::size_t> RuleLines(const std::vector<std::string>& lines) {
  std::vector<std::size_t> result;
  bool in_rules = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string s = Significant(lines[i]);
    if (s.empty()) continue;
    if (s.front() == '[') {
      in_rules = KindOf(s) == Kind::kRules;
      continue;
    }
    if (in_rules) result.push_back(i + 1);
  }
  return result;
}

void CheckFisText(const std::string& where, const std::vector<std::string>& lines) {
  CheckControlBytes(where, lines);

  std::vector<Section> sections;
  std::optional<Declared> num_inputs, num_outputs, num_rules;
  std::size_t system_line = 0;
  std::size_t rules = 0;
  std::size_t rules_sections = 0;
  Kind in = Kind::kNone;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const std::string s = Significant(line);
    if (s.empty()) continue;
    if (const Kind k = KindOf(s); k != Kind::kNone) {
      in = k;
      if (k == Kind::kRules) {
        ++rules_sections;
      } else if (k == Kind::kSystem && system_line != 0) {
        Fail(
            where, i + 1, 0,
            "a second [System] section (the first is at line " + std::to_string(system_line) + ")");
      } else {
        if (k == Kind::kSystem) system_line = i + 1;
        sections.push_back({k, s, i + 1, 0, std::nullopt});
      }
      continue;
    }
    if (in == Kind::kRules) {
      ++rules;
      continue;
    }
    const std::optional<KeyValue> kv = SplitKeyValue(line);
    if (!kv || in == Kind::kNone) continue;  // fuzzylite has said what is wrong with it
    const Declared d{i + 1, kv->value_col, kv->value};
    if (in == Kind::kSystem) {
      if (kv->key == "NumInputs") num_inputs = d;
      if (kv->key == "NumOutputs") num_outputs = d;
      if (kv->key == "NumRules") num_rules = d;
      continue;
    }
    Section& section = sections.back();
    const std::string kind = in == Kind::kInput ? "input" : "output";
    if (kv->key == "NumMFs") {
      section.num_mfs = d;
    } else if (kv->key == "Name") {
      CheckName(where, i + 1, line, kv->value_offset, line.size(), kind + " name");
    } else if (StartsWith(kv->key, "MF")) {
      ++section.terms;
      const std::size_t colon = line.find(':', kv->value_offset);
      CheckName(where, i + 1, line, kv->value_offset,
                colon == std::string::npos ? line.size() : colon, "term name");
    }
  }

  if (system_line == 0) {
    throw FuzzyError(where +
                     ": no [System] section (it declares NumInputs=, NumOutputs= and NumRules=)");
  }
  std::size_t inputs = 0;
  std::size_t outputs = 0;
  for (const Section& section : sections) {
    if (section.kind == Kind::kSystem) continue;
    (section.kind == Kind::kInput ? inputs : outputs) += 1;
    if (!section.num_mfs) {
      Fail(where, section.line, 0,
           section.header + " has no NumMFs= (the count of its MF<k>= terms)");
    }
    const std::size_t declared = Count(where, section.header, "NumMFs", *section.num_mfs);
    if (declared != section.terms) {
      Fail(where, section.num_mfs->line, section.num_mfs->col,
           section.header + " NumMFs=" + section.num_mfs->text + " but the section holds " +
               std::to_string(section.terms) + " MF<k>= terms");
    }
  }
  auto check = [&](const std::optional<Declared>& d, const std::string& key, std::size_t held,
                   const std::string& holds) {
    if (!d) {
      Fail(where, system_line, 0,
           "[System] has no " + key + "= (the file must state how many it holds)");
    }
    if (Count(where, "[System]", key, *d) != held) {
      Fail(where, d->line, d->col, "[System] " + key + "=" + d->text + " but " + holds);
    }
  };
  check(num_inputs, "NumInputs", inputs,
        "the file holds " + std::to_string(inputs) + " [Input<k>] sections");
  check(num_outputs, "NumOutputs", outputs,
        "the file holds " + std::to_string(outputs) + " [Output<k>] sections");
  check(num_rules, "NumRules", rules,
        rules_sections == 0
            ? std::string("the file holds no rules (no [Rules] section)")
            : "the [Rules] section" + std::string(rules_sections > 1 ? "s hold " : " holds ") +
                  std::to_string(rules) + " rules");
}

}  // namespace brids::fuzzy::detail
