// CSV export of a session log: one file per recorded topic ("brids/pose" -> pose.csv), a row
// per sample (Q-tables: a row per state and action; episode records: a row per agent), the
// receive time first, every double with 17 significant digits (exact round trip). '#' lines
// at the top name the log, its wire schema and config. No DDS.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "deploy/recorder/log_format.hpp"
#include "idl/config/brids_config.pb.h"

namespace brids::record {

// "brids/qtable_merged" -> "qtable_merged.csv".
std::string CsvName(std::string_view topic);

// Writes the CSV of every selected topic of 'log' that has samples, and config.pbtxt (the
// recorded config), into 'dir'; returns the files written. 'source' names the log in the
// '#' lines. Throws LogError naming a file that cannot be written.
std::vector<std::filesystem::path> ExportCsv(const LogContents& log,
                                             const std::filesystem::path& source,
                                             const std::filesystem::path& dir,
                                             const std::vector<std::string>& topics = {});

// The config recorded in the header (text format); throws LogError naming 'source' when it
// does not parse.
config::Config RecordedConfig(const LogHeader& header, const std::filesystem::path& source);

}  // namespace brids::record
