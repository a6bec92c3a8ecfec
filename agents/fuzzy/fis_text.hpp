// The text of a MATLAB .fis file as fuzzylite's FisImporter reads it, and the checks of it that
// fuzzylite does not make (internal to brids_fuzzy; FuzzySystem::Load runs them).
//
// fuzzylite ignores the declared counts (NumInputs, NumOutputs, NumRules, NumMFs) and reads
// whatever the file holds, so a file that lost a rule (68 of the declared 69) or was cut short
// loaded silently and changed every result; and it drops the characters of a name that are not
// letters, digits, '_' or '.', so a control byte inside a name vanished without a word.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace brids::fuzzy::detail {

// The lines of 'text' (std::getline: '\n' ends a line, a trailing '\r' stays).
std::vector<std::string> SplitLines(const std::string& text);

// What the importer keeps of a line: without "//" and "#" comments and surrounding blanks;
// "" for a blank line or one starting with '%'.
std::string Significant(const std::string& line);

// 1-based file line of each rule line of the [Rules] sections, in order.
std::vector<std::size_t> RuleLines(const std::vector<std::string>& lines);

// Checks, in this order, and throws FuzzyError("<where>:<line>:<col>: <what>") at the first
// problem:
//  - no byte of the file is a control byte (below 0x20 but tab and a line's final '\r') or DEL;
//  - every input and output Name= and every MF<k>= term name holds only the characters
//    fuzzylite keeps (letters, digits, '_', '.'): the column is the first other one;
//  - [System] states NumInputs=, NumOutputs= and NumRules=, each [Input<k>] / [Output<k>]
//    NumMFs=, as counts (non-negative integers), and each agrees with what the file holds:
//    the number of [Input...] / [Output...] sections, of MF<k>= lines in the section, of rule
//    lines in the [Rules] sections. A mismatch names the declaration (its value's column), e.g.
//    "reward.fis:52:10: [System] NumRules=69 but the [Rules] section holds 68 rules (line 99
//    to 166)"; a missing one names the section's header line.
// Call it after fuzzylite imported the file (its syntax errors name their line first).
void CheckFisText(const std::string& where, const std::vector<std::string>& lines);

}  // namespace brids::fuzzy::detail
