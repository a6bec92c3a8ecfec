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

// The beetle's entity id on the wire (idl/wire/brids.idl INSECT_ENTITY_ID, wire schema 8;
// idl/dds static_asserts the two agree): robots are 1..N, so it caps no robot count. A
// distributed deployment refuses a perception.beetle.entity_id other than this (the tracker
// would publish the beetle where no node looks for it).
inline constexpr std::uint32_t kInsectEntityId = 0;

// What bounds the learners one machine hosts: every participant on a machine takes a Cyclone
// participant index i and the unicast ports 7400 + gain x domain + 10 + 2i and + 11 + 2i;
// the generated XML grows the gain (ports per domain id, 250 by default) past 120 participants
// so no index reaches the next domain's ports (idl/dds/cyclone_xml.hpp PlanPorts), which
// leaves ports above 65535 as the one thing that cannot work. The participants one machine
// must hold are episode.agents (or, MULTI_MACHINE, runtime.network.learners_per_machine when
// set) + kParticipantsPerMachineBesideLearners + runtime.observers, the rule of
// dds::ParticipantsFor (a test in idl/dds checks both agree).
inline constexpr std::uint32_t kParticipantsPerMachineBesideLearners = 16;
std::uint32_t ParticipantsPerMachine(const Config& config);
// The most participants one machine can hold in DDS domain 'domain_id' (0..232): 29 063 in
// domain 0, 2 901 in 9, 523 in 54, 147 in 189, 63 in 232. A distributed deployment needing
// more is refused at load, naming episode.agents (or learners_per_machine) with file:line:col.
std::uint32_t MaxParticipantsPerMachine(std::uint32_t domain_id);
// runtime.network.shared_memory: the most learners one machine may host (refused at load
// beyond): the iceoryx queues of the transient-local topics are 16 deep (dds::kShmLatchedDepth),
// a burst of every learner's sample plus spares (idl/dds/shared_memory.hpp).
inline constexpr std::uint32_t kMaxSharedMemoryLearnersPerMachine = 12;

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
