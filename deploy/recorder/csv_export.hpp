// CSV export of a recording: one file per recorded topic ("brids/pose" -> pose.csv), '#' lines
// first naming the recording, its wire schema and config, then a header line and a row per
// sample. The columns come from the type's IDL members (wire::ForEachMember, generated from
// idl/wire/brids.idl), never from a list here: receive_unix_ns and source_timestamp_ns (the
// message's log and publish times), then every member in IDL order -- a scalar, enum (its
// number) or string is one column; a fixed array one column per element (name_0, name_1, ..);
// a sequence of scalars or strings one column, elements joined by ';'; a nested struct its
// members as name.member. A sequence of structs (EpisodeRecord.scores) gives the sample one
// row per element, its members as name.member. Doubles are written with 17 significant digits
// (they read back exactly). No DDS.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "deploy/recorder/session.hpp"
#include "idl/config/brids_config.pb.h"

namespace brids::record {

// "brids/qtable_merged" -> "qtable_merged.csv".
std::string CsvName(std::string_view topic);

// Writes the CSV of every selected topic of 'session' that has samples, and config.pbtxt (the
// recorded config), into 'dir'; returns the files written. 'source' names the recording in
// the '#' lines. Throws SessionError naming a file that cannot be written.
std::vector<std::filesystem::path> ExportCsv(const SessionContents& session,
                                             const std::filesystem::path& source,
                                             const std::filesystem::path& dir,
                                             const std::vector<std::string>& topics = {});

// The config recorded in the metadata (text format); throws SessionError naming 'source' when
// it does not parse.
config::Config RecordedConfig(const SessionInfo& info, const std::filesystem::path& source);

}  // namespace brids::record
