// Loading and checking BRIDS configuration files (protobuf text format).
//
// Every error names its place: "deploy/config/sim.pbtxt:12:5: learning.q.alpha: 1.5 is
// above the maximum 1". Ranges, units and required fields are declared once in the schema
// (idl/config/options.proto annotations) and checked here generically, together with the
// few cross-field rules (goal inside the arena, ascending bin edges, ...).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "idl/config/brids_config.pb.h"

namespace brids::config {

// Thrown for any unusable configuration; what() is one line naming file:line:col and field.
// The one place such messages are made printable: every byte that is not (a control byte,
// DEL, a byte outside well-formed UTF-8, a C1 control) is written as \xNN (EscapeUnprintable),
// so a message never echoes a file's raw bytes to a terminal or a log. (fuzzy::FuzzyError, the
// errors of a bad .fis, is a ConfigError too.)
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what);
  explicit ConfigError(const char* what) : ConfigError(std::string(what)) {}
};

// 'text' with every unprintable byte written as \xNN: bytes below 0x20 (tab and newline too:
// a message is one line), DEL, C1 controls (U+0080..U+009F) and bytes that are not part of a
// well-formed UTF-8 sequence. Printable UTF-8 (a path with accents, a µ) passes unchanged.
std::string EscapeUnprintable(std::string_view text);

struct LoadedConfig {
  Config config;
  std::filesystem::path file;  // the file it came from ("" for defaults)
  // Resolves 'relative' against the directory of 'file' (absolute paths pass through). The
  // path fields (ConfigPathFields) a base file states, or the schema defaults of one, are
  // rewritten when it is merged so that they resolve here as they did against the base's
  // folder: a relative path means the folder of the file that states it.
  [[nodiscard]] std::filesystem::path Resolve(const std::string& relative) const;
};

// The path fields (full names, "brids.config.Reward.fis_file"): a relative value resolves
// against the folder of the config file that states it (see LoadedConfig). Other path-like
// strings (run.out_dir, learning.evaluation.policy_file) are relative to the working directory.
const std::vector<std::string>& ConfigPathFields();
bool IsConfigPath(const google::protobuf::FieldDescriptor* field);

// The node kinds runtime.launch accepts (brids_<kind> programs that take --config); a launch
// node of another kind without 'program' is refused when the config loads.
const std::vector<std::string>& NodeKinds();

// Who runs the configuration. A few settings exist only in the in-process runner and the study
// so far (sharing.every_iterations > 0); loading or checking a config for
// the distributed deployment (the default: brids_launch and every node, through
// idl/dds/node_runtime) refuses them with a ConfigError naming the setting, so a node exits 2
// at load instead of silently sharing once per episode. brids_inprocess and brids_study load
// with kInProcess.
enum class Deployment { kDistributed, kInProcess };

// The most learners a distributed deployment may have: robots are entity ids 1..N on the
// wire, and the insect's is 100 (idl/wire/brids.idl INSECT_ENTITY_ID; idl/dds static_asserts
// the two agree), so episode.agents above this is refused for kDistributed.
inline constexpr std::uint32_t kMaxDistributedAgents = 99;

// Reads 'path', applies 'overrides' ("learning.q.alpha=0.5", later ones win), and checks
// the result (for 'deployment'). Throws ConfigError.
LoadedConfig LoadConfig(const std::filesystem::path& path,
                        const std::vector<std::string>& overrides = {},
                        Deployment deployment = Deployment::kDistributed);

// Parses text-format 'text' as if it were the contents of 'display_name'. Throws ConfigError.
LoadedConfig ParseConfig(const std::string& text, const std::filesystem::path& display_name,
                         const std::vector<std::string>& overrides = {},
                         Deployment deployment = Deployment::kDistributed);

// Sets one field from "dotted.path=value" (text-format value syntax; enums by name).
// "a.list=1,2,3" replaces a whole list of values. A list entry is addressed by a 0-based index:
// "world.agent[1].speed_factor=0.5" (a list of sections), "learning.state.distance_edges_mm[0]=70"
// (one value of a list); index == the list's size appends a new entry, a larger one is an error
// naming the path, the index and the size. Throws ConfigError naming the override.
void ApplyOverride(Config& config, const std::string& assignment);

// Checks ranges and cross-field rules of an already-built config (and what 'deployment' does
// not implement); 'where' prefixes errors. Throws ConfigError.
void CheckConfig(const Config& config, const std::string& where,
                 Deployment deployment = Deployment::kDistributed);

}  // namespace brids::config
