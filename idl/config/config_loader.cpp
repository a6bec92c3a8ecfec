#include "idl/config/config_loader.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "idl/config/options.pb.h"
#include "idl/core/file_bytes.hpp"

namespace brids::config {

std::string EscapeUnprintable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  auto escape = [&out](unsigned char c) {
    static constexpr char kHex[] = "0123456789abcdef";
    out += "\\x";
    out += kHex[c >> 4];
    out += kHex[c & 0xf];
  };
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      ++i;
      continue;
    }
    // A well-formed UTF-8 sequence (no overlong forms, no surrogates, at most U+10FFFF) of a
    // character that is not a C1 control passes whole; anything else is escaped byte by byte.
    const std::size_t n = c >= 0xc2 && c <= 0xdf   ? 2
                          : c >= 0xe0 && c <= 0xef ? 3
                          : c >= 0xf0 && c <= 0xf4 ? 4
                                                   : 0;
    bool ok = n > 0 && i + n <= text.size();
    for (std::size_t k = 1; ok && k < n; ++k) {
      ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    }
    if (ok) {
      const auto c1 = static_cast<unsigned char>(text[i + 1]);
      if ((c == 0xe0 && c1 < 0xa0) || (c == 0xed && c1 >= 0xa0) || (c == 0xf0 && c1 < 0x90) ||
          (c == 0xf4 && c1 >= 0x90) || (c == 0xc2 && c1 < 0xa0)) {
        ok = false;  // overlong, surrogate, beyond U+10FFFF, or a C1 control
      }
    }
    if (!ok) {
      escape(c);
      ++i;
      continue;
    }
    out.append(text.substr(i, n));
    i += n;
  }
  return out;
}

ConfigError::ConfigError(const std::string& what) : std::runtime_error(EscapeUnprintable(what)) {}

namespace {

namespace pb = google::protobuf;

std::string EnumNames(const pb::EnumDescriptor* e) {
  std::string out;
  for (int i = 0; i < e->value_count(); ++i) out += (i ? ", " : "") + e->value(i)->name();
  return out;
}

// The valid names of every enum field called 'field' in the schema, for a parser error
// 'Unknown enumeration value of "X" for field "F".' (which names neither the type nor them).
std::string ValidEnumNames(const std::string& message) {
  const std::string key = "for field \"";
  const auto at = message.find(key);
  if (message.rfind("Unknown enumeration value", 0) != 0 || at == std::string::npos) return "";
  const std::string field =
      message.substr(at + key.size(), message.find('"', at + key.size()) - at - key.size());
  std::vector<const pb::Descriptor*> todo{Config::descriptor()};
  std::vector<const pb::Descriptor*> seen;
  std::vector<const pb::EnumDescriptor*> found;
  while (!todo.empty()) {
    const pb::Descriptor* d = todo.back();
    todo.pop_back();
    if (std::find(seen.begin(), seen.end(), d) != seen.end()) continue;
    seen.push_back(d);
    for (int i = 0; i < d->field_count(); ++i) {
      const pb::FieldDescriptor* f = d->field(i);
      if (f->message_type() != nullptr) todo.push_back(f->message_type());
      if (f->enum_type() != nullptr && f->name() == field &&
          std::find(found.begin(), found.end(), f->enum_type()) == found.end()) {
        found.push_back(f->enum_type());
      }
    }
  }
  std::string out;
  for (const pb::EnumDescriptor* e : found) {
    out += std::string(out.empty() ? " (valid: " : "; ") +
           (found.size() > 1 ? e->full_name() + ": " : "") + EnumNames(e);
  }
  return out.empty() ? out : out + ")";
}

class CollectingErrors : public pb::io::ErrorCollector {
 public:
  explicit CollectingErrors(std::string file) : file_(std::move(file)) {}
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (first_.empty()) {
      first_ = file_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " +
               message + ValidEnumNames(message);
    }
  }
  void AddWarning(int, pb::io::ColumnNumber, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string file_;
  std::string first_;
};

// Where a field sits in the file; falls back to the file name alone.
struct Locator {
  std::string file;
  const pb::TextFormat::ParseInfoTree* tree = nullptr;

  std::string At(const pb::FieldDescriptor* field, int index) const {
    if (tree != nullptr) {
      const auto loc = tree->GetLocation(field, field->is_repeated() ? index : -1);
      if (loc.line >= 0) {
        return file + ":" + std::to_string(loc.line + 1) + ":" + std::to_string(loc.column + 1);
      }
    }
    return file;
  }
  Locator Child(const pb::FieldDescriptor* field, int index) const {
    Locator child{file, nullptr};
    if (tree != nullptr)
      child.tree = tree->GetTreeForNested(field, field->is_repeated() ? index : -1);
    return child;
  }
};

[[noreturn]] void Fail(const std::string& where, const std::string& path, const std::string& what) {
  throw ConfigError(where + ": " + path + ": " + what);
}

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::optional<double> NumericValue(const pb::Message& m, const pb::FieldDescriptor* f, int i) {
  const pb::Reflection* r = m.GetReflection();
  const bool rep = f->is_repeated();
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(m, f, i) : r->GetDouble(m, f);
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r->GetRepeatedFloat(m, f, i) : r->GetFloat(m, f);
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(m, f, i) : r->GetInt32(m, f);
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(m, f, i) : r->GetInt64(m, f));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(m, f, i) : r->GetUInt32(m, f);
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(m, f, i) : r->GetUInt64(m, f));
    default:
      return std::nullopt;
  }
}

// Walks every field that is set (or has a declared default that will be used) and checks
// the FieldSpec annotations. Unset fields take schema defaults, which are checked too, so a
// bad default in the schema cannot slip through.
void CheckMessage(const pb::Message& m, const std::string& prefix, const Locator& loc) {
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* r = m.GetReflection();
  for (int fi = 0; fi < d->field_count(); ++fi) {
    const pb::FieldDescriptor* f = d->field(fi);
    const std::string path = prefix.empty() ? f->name() : prefix + "." + f->name();
    const FieldSpec& spec = f->options().GetExtension(brids::config::spec);
    const int count = f->is_repeated() ? r->FieldSize(m, f) : 1;
    const bool present = f->is_repeated() ? count > 0 : r->HasField(m, f);
    if (spec.required() && !present) {
      Fail(loc.file, path, "is required but not set");
    }
    if (spec.nonempty()) {
      const bool empty = f->is_repeated() ? count == 0
                         : f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING
                             ? r->GetString(m, f).empty()
                             : false;
      if (empty) Fail(present ? loc.At(f, 0) : loc.file, path, "must not be empty");
    }
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      for (int i = 0; i < (present ? count : 0); ++i) {
        const pb::Message& child =
            f->is_repeated() ? r->GetRepeatedMessage(m, f, i) : r->GetMessage(m, f);
        const std::string cpath = f->is_repeated() ? path + "[" + std::to_string(i) + "]" : path;
        CheckMessage(child, cpath, loc.Child(f, i));
      }
      continue;
    }
    for (int i = 0; i < count; ++i) {
      const auto value = NumericValue(m, f, i);
      if (!value) continue;
      const std::string where = present ? loc.At(f, i) : loc.file + " (schema default)";
      const std::string ipath = f->is_repeated() ? path + "[" + std::to_string(i) + "]" : path;
      if (!std::isfinite(*value)) Fail(where, ipath, "must be a finite number, got " + Num(*value));
      if (spec.has_min() && *value < spec.min()) {
        Fail(where, ipath,
             Num(*value) + " is below the minimum " + Num(spec.min()) +
                 (spec.unit().empty() ? "" : " " + spec.unit()));
      }
      if (spec.has_max() && *value > spec.max()) {
        Fail(where, ipath,
             Num(*value) + " is above the maximum " + Num(spec.max()) +
                 (spec.unit().empty() ? "" : " " + spec.unit()));
      }
    }
  }
}

// Rules that involve more than one field.
void CheckCrossFields(const Config& c, const std::string& where) {
  const World& w = c.world();
  if (w.goal().x_mm() > w.arena().width_mm() || w.goal().y_mm() > w.arena().height_mm()) {
    Fail(where, "world.goal",
         "(" + Num(w.goal().x_mm()) + ", " + Num(w.goal().y_mm()) + ") lies outside the arena " +
             Num(w.arena().width_mm()) + " x " + Num(w.arena().height_mm()) + " mm");
  }
  if (w.start().has_insect()) {
    const Point& p = w.start().insect();
    if (p.x_mm() < 0 || p.y_mm() < 0 || p.x_mm() > w.arena().width_mm() ||
        p.y_mm() > w.arena().height_mm()) {
      Fail(where, "world.start.insect",
           "(" + Num(p.x_mm()) + ", " + Num(p.y_mm()) + ") lies outside the arena");
    }
  }
  if (w.start().robot_ring_min_mm() > w.start().robot_ring_max_mm()) {
    Fail(where, "world.start.robot_ring_min_mm",
         "must not exceed robot_ring_max_mm (" + Num(w.start().robot_ring_max_mm()) + ")");
  }
  const auto& edges = c.learning().state().distance_edges_mm();
  for (int i = 1; i < edges.size(); ++i) {
    if (!(edges[i] > edges[i - 1])) {
      Fail(where, "learning.state.distance_edges_mm",
           "edges must be strictly ascending (" + Num(edges[i - 1]) + " then " + Num(edges[i]) +
               ")");
    }
  }
  const QLearning& q = c.learning().q();
  if (q.epsilon_min() > q.epsilon()) {
    Fail(where, "learning.q.epsilon_min", "must not exceed epsilon (" + Num(q.epsilon()) + ")");
  }
}

// runtime.launch: every node's kind names a brids_<kind> program (one with 'program' runs
// that instead), so a typo is refused here, not by exec in the launcher.
void CheckLaunchKinds(const Config& c, const Locator& loc) {
  const pb::FieldDescriptor* runtime_f = Config::descriptor()->FindFieldByName("runtime");
  const pb::FieldDescriptor* launch_f = Runtime::descriptor()->FindFieldByName("launch");
  const pb::FieldDescriptor* node_f = Launch::descriptor()->FindFieldByName("node");
  const pb::FieldDescriptor* kind_f = LaunchNode::descriptor()->FindFieldByName("kind");
  const Locator launch = loc.Child(runtime_f, 0).Child(launch_f, 0);
  const auto& kinds = NodeKinds();
  for (int i = 0; i < c.runtime().launch().node_size(); ++i) {
    const LaunchNode& node = c.runtime().launch().node(i);
    if (node.has_program() || node.kind().empty()) continue;  // empty: CheckMessage says so
    if (std::find(kinds.begin(), kinds.end(), node.kind()) != kinds.end()) continue;
    std::string valid;
    for (const auto& k : kinds) valid += (valid.empty() ? "" : ", ") + k;
    Fail(launch.Child(node_f, i).At(kind_f, 0),
         "runtime.launch.node[" + std::to_string(i) + "].kind",
         "unknown node kind '" + node.kind() + "' (valid: " + valid +
             "; or set 'program' to run another program)");
  }
}

// Path fields (ConfigPathFields) of 'm' and its sections: 'visit' gets each set, non-empty one.
void ForEachPath(pb::Message* m,
                 const std::function<void(pb::Message*, const pb::FieldDescriptor*, int)>& visit) {
  const pb::Reflection* r = m->GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(*m, &fields);
  for (const pb::FieldDescriptor* f : fields) {
    const int count = f->is_repeated() ? r->FieldSize(*m, f) : 1;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      for (int i = 0; i < count; ++i) {
        ForEachPath(f->is_repeated() ? r->MutableRepeatedMessage(m, f, i) : r->MutableMessage(m, f),
                    visit);
      }
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING && IsConfigPath(f)) {
      for (int i = 0; i < count; ++i) visit(m, f, f->is_repeated() ? i : -1);
    }
  }
}

// True when 'd' or one of its sections (not lists) has a path field with a schema default.
bool HasDefaultPath(const pb::Descriptor* d, int depth) {
  if (depth > 16) return false;
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (HasDefaultPath(f->message_type(), depth + 1)) return true;
    } else if (IsConfigPath(f) && f->has_default_value()) {
      return true;
    }
  }
  return false;
}

// Sets every path field the schema gives a default (learning.reward.fis_file, ...) that 'm'
// leaves unset, in sections that are not lists: the first file of a base chain states them.
void StateDefaultPaths(pb::Message* m, int depth = 0) {
  if (depth > 16) return;
  const pb::Descriptor* d = m->GetDescriptor();
  const pb::Reflection* r = m->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (HasDefaultPath(f->message_type(), 0))
        StateDefaultPaths(r->MutableMessage(m, f), depth + 1);
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING && IsConfigPath(f) &&
               f->has_default_value() && !r->HasField(*m, f)) {
      r->SetString(m, f, f->default_value_string());
    }
  }
}

// The folder 'file' is in, absolute.
std::filesystem::path FolderOf(const std::filesystem::path& file) {
  return std::filesystem::absolute(file).lexically_normal().parent_path();
}

// A base's relative paths, made to mean the same from the amending file's folder: unchanged
// when both files share a folder, else absolute (the base's folder joined with the path), the
// schema's path defaults included.
void RebasePaths(Config& config, const std::filesystem::path& base_file,
                 const std::filesystem::path& amending_file) {
  const std::filesystem::path from = FolderOf(base_file);
  if (from == FolderOf(amending_file)) return;
  // Up to the first change of folder every file of the chain shares the root's folder, so the
  // schema's defaults mean 'from' here.
  StateDefaultPaths(&config);
  ForEachPath(&config, [&](pb::Message* m, const pb::FieldDescriptor* f, int i) {
    const pb::Reflection* r = m->GetReflection();
    const std::string value = i < 0 ? r->GetString(*m, f) : r->GetRepeatedString(*m, f, i);
    if (value.empty() || std::filesystem::path(value).is_absolute()) return;
    const std::string rebased = (from / value).lexically_normal().string();
    if (i < 0) {
      r->SetString(m, f, rebased);
    } else {
      r->SetRepeatedString(m, f, i, rebased);
    }
  });
}

// Writes every field set in 'from' over 'to': sections field by field, lists and values
// whole (a list in the amending file replaces the base's list).
void MergeReplacing(const pb::Message& from, pb::Message* to) {
  const pb::Reflection* r = from.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(from, &fields);
  std::vector<const pb::FieldDescriptor*> whole;  // values and lists: taken as they are
  for (const pb::FieldDescriptor* f : fields) {
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE && !f->is_repeated()) {
      MergeReplacing(r->GetMessage(from, f), to->GetReflection()->MutableMessage(to, f));
    } else {
      whole.push_back(f);
    }
  }
  if (whole.empty()) return;
  std::unique_ptr<pb::Message> copy(from.New());
  copy->CopyFrom(from);
  to->GetReflection()->SwapFields(to, copy.get(), whole);
}

// A machine of the deployment must hold its participants within Cyclone's ports.
void CheckParticipantsPerMachine(const Config& c, const Locator& loc) {
  const std::uint32_t domain = c.runtime().domain_id();
  const std::uint32_t need = ParticipantsPerMachine(c);
  const std::uint32_t most = MaxParticipantsPerMachine(domain);
  if (need <= most) return;
  const auto& network = c.runtime().network();
  const bool per_machine = network.profile() == Network::MULTI_MACHINE &&
                           network.learners_per_machine() > 0 &&
                           network.learners_per_machine() < c.episode().agents();
  const std::uint32_t learners = need - kParticipantsPerMachineBesideLearners -
                                 c.runtime().observers();
  std::string where;
  std::string path;
  if (per_machine) {
    const pb::FieldDescriptor* runtime_f = Config::descriptor()->FindFieldByName("runtime");
    const pb::FieldDescriptor* network_f = Runtime::descriptor()->FindFieldByName("network");
    const pb::FieldDescriptor* lpm_f = Network::descriptor()->FindFieldByName("learners_per_machine");
    where = loc.Child(runtime_f, 0).Child(network_f, 0).At(lpm_f, 0);
    path = "runtime.network.learners_per_machine";
  } else {
    const pb::FieldDescriptor* episode_f = Config::descriptor()->FindFieldByName("episode");
    const pb::FieldDescriptor* agents_f = Episode::descriptor()->FindFieldByName("agents");
    where = loc.Child(episode_f, 0).At(agents_f, 0);
    path = "episode.agents";
  }
  const std::uint32_t most_learners =
      most > kParticipantsPerMachineBesideLearners + c.runtime().observers()
          ? most - kParticipantsPerMachineBesideLearners - c.runtime().observers()
          : 0;
  Fail(where, path,
       std::to_string(learners) + ": " + std::to_string(need) + " participants on one machine (" +
           std::to_string(learners) + " learners + " +
           std::to_string(kParticipantsPerMachineBesideLearners) + " + runtime.observers " +
           std::to_string(c.runtime().observers()) +
           (per_machine ? ")" : "; every learner may be on one machine: LOOPBACK, or no "
                                "runtime.network.learners_per_machine)") +
           " need UDP ports past 65535 in runtime.domain_id " + std::to_string(domain) +
           " (Cyclone's 7400 + gain x domain + 11 + 2 x index); at most " +
           std::to_string(most) + " participants, " + std::to_string(most_learners) +
           " learners, per machine in that domain: use a smaller runtime.domain_id" +
           (per_machine ? " or more machines"
                        : " or spread the learners over machines (MULTI_MACHINE, "
                          "runtime.network.learners_per_machine)"));
}

// Cyclone DDS 0.10 hands same-machine samples to iceoryx outside DDS Security: no encryption,
// no access control (any process that registers with RouDi reads them; idl/dds/shared_memory.hpp).
// And its queues hold a burst of at most kMaxSharedMemoryLearnersPerMachine learners' samples.
void CheckSharedMemory(const Config& c, const Locator& loc) {
  if (!c.runtime().network().shared_memory()) return;
  const pb::FieldDescriptor* runtime_f = Config::descriptor()->FindFieldByName("runtime");
  const pb::FieldDescriptor* network_f = Runtime::descriptor()->FindFieldByName("network");
  const pb::FieldDescriptor* shm_f = Network::descriptor()->FindFieldByName("shared_memory");
  const std::string where = loc.Child(runtime_f, 0).Child(network_f, 0).At(shm_f, 0);
  if (c.security().enabled()) {
    Fail(where, "runtime.network.shared_memory",
         "true together with security.enabled: Cyclone DDS 0.10 passes same-machine samples "
         "through iceoryx, outside DDS Security's encryption and access control; set one of "
         "them false");
  }
  const std::uint32_t learners =
      ParticipantsPerMachine(c) - kParticipantsPerMachineBesideLearners - c.runtime().observers();
  if (learners > kMaxSharedMemoryLearnersPerMachine) {
    Fail(where, "runtime.network.shared_memory",
         "true with " + std::to_string(learners) +
             " learners on one machine: Cyclone 0.10's iceoryx queues of the transient-local "
             "topics (statistics, Q-tables) hold 16 samples, a burst of at most " +
             std::to_string(kMaxSharedMemoryLearnersPerMachine) +
             " learners' (idl/dds/shared_memory.hpp); more would lose samples: set it false, or "
             "spread the learners (runtime.network.learners_per_machine)");
  }
}

// What the distributed nodes do not implement yet, checked on the final config
// (after base files and overrides: a base's or an override's value counts where it ends up).
void CheckDeployment(const Config& c, Deployment deployment, const Locator& loc) {
  if (deployment == Deployment::kInProcess) return;
  CheckParticipantsPerMachine(c, loc);
  CheckSharedMemory(c, loc);
  if (c.perception().beetle().entity_id() != kInsectEntityId) {
    const pb::FieldDescriptor* perception_f = Config::descriptor()->FindFieldByName("perception");
    const pb::FieldDescriptor* beetle_f = Perception::descriptor()->FindFieldByName("beetle");
    const pb::FieldDescriptor* id_f = BeetleDetector::descriptor()->FindFieldByName("entity_id");
    Fail(loc.Child(perception_f, 0).Child(beetle_f, 0).At(id_f, 0), "perception.beetle.entity_id",
         std::to_string(c.perception().beetle().entity_id()) +
             ": the nodes take the beetle as entity " + std::to_string(kInsectEntityId) +
             " on brids/pose (wire schema 8; it was 100 before): remove the line (the default is " +
             std::to_string(kInsectEntityId) + ")");
  }
  if (c.sharing().every_iterations() == 0) return;
  const pb::FieldDescriptor* sharing_f = Config::descriptor()->FindFieldByName("sharing");
  const pb::FieldDescriptor* every_f = Sharing::descriptor()->FindFieldByName("every_iterations");
  Fail(loc.Child(sharing_f, 0).At(every_f, 0), "sharing.every_iterations",
       std::to_string(c.sharing().every_iterations()) +
           ": sharing within an episode is only in the in-process runner and the study so far "
           "(brids_inprocess, brids_study); the distributed nodes share once per episode "
           "(set 0 or leave it out)");
}

constexpr int kMaxBaseDepth = 8;
LoadedConfig LoadFile(const std::filesystem::path& path, int depth);

LoadedConfig ParseWithOverrides(const std::string& text, const std::filesystem::path& name,
                                const std::vector<std::string>& overrides, int depth = 0,
                                Deployment deployment = Deployment::kInProcess) {
  LoadedConfig out;
  out.file = name;
  pb::TextFormat::Parser parser;
  CollectingErrors errors(name.string());
  pb::TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &out.config)) {
    throw ConfigError(errors.first().empty() ? name.string() + ": cannot parse" : errors.first());
  }
  if (out.config.has_base()) {
    const Locator here{name.string(), &tree};
    const std::string at = here.At(Config::descriptor()->FindFieldByName("base"), 0);
    if (depth >= kMaxBaseDepth) {
      throw ConfigError(at + ": base: more than " + std::to_string(kMaxBaseDepth) +
                        " files deep (a cycle of bases?)");
    }
    const std::filesystem::path base = out.Resolve(out.config.base());
    if (!std::filesystem::is_regular_file(base)) {
      const bool there = std::filesystem::exists(base);
      throw ConfigError(at + ": base '" + out.config.base() + "' " +
                        (there ? "is not a file (" + base.string() + ")"
                               : "not found (looked in " + FolderOf(base).string() +
                                     (std::filesystem::path(out.config.base()).is_absolute()
                                          ? std::string(")")
                                          : "; a relative base is relative to this file)")));
    }
    Config merged = LoadFile(base, depth + 1).config;
    RebasePaths(merged, base, name);
    MergeReplacing(out.config, &merged);
    out.config = std::move(merged);
  }
  CheckMessage(out.config, "", Locator{name.string(), &tree});
  CheckLaunchKinds(out.config, Locator{name.string(), &tree});
  CheckCrossFields(out.config, name.string());
  for (const std::string& o : overrides) ApplyOverride(out.config, o);
  if (!overrides.empty()) {
    CheckConfig(out.config, name.string() + " (with overrides)", deployment);
  } else {
    CheckDeployment(out.config, deployment, Locator{name.string(), &tree});
  }
  return out;
}

}  // namespace

const std::vector<std::string>& ConfigPathFields() {
  static const std::vector<std::string> fields{"brids.config.Reward.fis_file",
                                               "brids.config.Sharing.expertise_fis_file",
                                               "brids.config.CameraSource.path",
                                               "brids.config.CameraCalibration.intrinsics_file",
                                               "brids.config.CameraCalibration.homography_file",
                                               "brids.config.RobotLink.device",
                                               "brids.config.RobotLink.actuator_device",
                                               "brids.config.Security.dir"};
  return fields;
}

bool IsConfigPath(const google::protobuf::FieldDescriptor* field) {
  const auto& fields = ConfigPathFields();
  return std::find(fields.begin(), fields.end(), field->full_name()) != fields.end();
}

const std::vector<std::string>& NodeKinds() {
  static const std::vector<std::string> kinds{
      "agent",    "bridge", "coordinator", "dds_probe", "epuck_emulator", "formation",
      "recorder", "replay", "simulator",   "teleop",    "tracker",        "viewer",
      "web"};
  return kinds;
}

std::filesystem::path LoadedConfig::Resolve(const std::string& relative) const {
  std::filesystem::path p(relative);
  if (p.is_absolute() || file.empty()) return p;
  return (file.parent_path() / p).lexically_normal();
}

namespace {
std::string ReadConfigFile(const std::filesystem::path& path) {
  std::optional<std::string> text = ReadFileBytes(path);
  if (!text) {
    throw ConfigError(path.string() + ": cannot open configuration file (" +
                      (std::filesystem::exists(path) ? "not readable" : "no such file") + ")");
  }
  return std::move(*text);
}

LoadedConfig LoadFile(const std::filesystem::path& path, int depth) {
  return ParseWithOverrides(ReadConfigFile(path), path, {}, depth);
}
}  // namespace

std::uint32_t ParticipantsPerMachine(const Config& config) {
  const auto& network = config.runtime().network();
  std::uint32_t learners = config.episode().agents();
  if (network.profile() == Network::MULTI_MACHINE && network.learners_per_machine() > 0) {
    learners = std::min(learners, network.learners_per_machine());
  }
  return learners + kParticipantsPerMachineBesideLearners + config.runtime().observers();
}

std::uint32_t MaxParticipantsPerMachine(std::uint32_t domain_id) {
  // Participant P-1's data port 7400 + g d + 11 + 2 (P - 1) must be <= 65535, with the gain
  // g = 250 while every index stays below the next domain's base (P <= 120), else 2 P + 10.
  constexpr std::int64_t kRoom = 65535 - 7400 - 9;  // 2 P + g d <= kRoom
  const std::int64_t d = domain_id;
  const std::int64_t grown = (kRoom - 10 * d) / (2 * (d + 1));
  if (grown > 120) return static_cast<std::uint32_t>(grown);
  return static_cast<std::uint32_t>(std::clamp<std::int64_t>((kRoom - 250 * d) / 2, 0, 120));
}

LoadedConfig LoadConfig(const std::filesystem::path& path,
                        const std::vector<std::string>& overrides, Deployment deployment) {
  return ParseWithOverrides(ReadConfigFile(path), path, overrides, 0, deployment);
}

LoadedConfig ParseConfig(const std::string& text, const std::filesystem::path& display_name,
                         const std::vector<std::string>& overrides, Deployment deployment) {
  return ParseWithOverrides(text, display_name, overrides, 0, deployment);
}

namespace {

// One step of an override path: "name" or "name[index]".
struct PathStep {
  std::string name;
  std::optional<std::size_t> index;
};

PathStep ParseStep(const std::string& where, const std::string& step) {
  const auto open = step.find('[');
  if (open == std::string::npos) {
    if (step.find(']') != std::string::npos)
      throw ConfigError(where + ": stray ']' in '" + step + "'");
    return {step, std::nullopt};
  }
  const std::string digits = step.substr(open + 1, step.size() - open - 2);
  if (step.back() != ']' || open == 0 || digits.empty() ||
      digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) {
    throw ConfigError(where + ": '" + step + "': expected name[index] with a non-negative index");
  }
  return {step.substr(0, open), static_cast<std::size_t>(std::stoul(digits))};
}

// Replaces the whole list 'f' of 'msg' with the text-format items (a,b,c).
void SetList(pb::Message* msg, const pb::FieldDescriptor* f, const std::vector<std::string>& items,
             const std::string& where, const std::string& path, const std::string& value) {
  msg->GetReflection()->ClearField(msg, f);
  std::string text;
  for (const auto& item : items) text += f->name() + ": " + item + "\n";
  pb::TextFormat::Parser parser;
  if (!parser.MergeFromString(text, msg)) {
    throw ConfigError(where + ": cannot parse '" + value + "' as a list for " + path);
  }
}

std::string OutOfRange(const std::string& where, const std::string& at, std::size_t index,
                       int size) {
  return where + ": " + at + ": index " + std::to_string(index) +
         " is out of range (the list has " + std::to_string(size) +
         (size == 1 ? " entry" : " entries") + ", indexed from 0; index " + std::to_string(size) +
         " appends one)";
}

}  // namespace

void ApplyOverride(Config& config, const std::string& assignment) {
  const std::string where = "override '" + assignment + "'";
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(where + ": expected dotted.field.path=value");
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  pb::Message* msg = &config;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    const PathStep step =
        ParseStep(where, path.substr(start, dot == std::string::npos ? dot : dot - start));
    const std::string& name = step.name;
    // The path up to and including this step, for error messages ("world.agent[1]").
    const std::string at = path.substr(0, dot == std::string::npos ? path.size() : dot);
    const pb::FieldDescriptor* f = msg->GetDescriptor()->FindFieldByName(name);
    if (f == nullptr) {
      throw ConfigError(where + ": " + msg->GetDescriptor()->full_name() + " has no field '" +
                        name + "'");
    }
    if (step.index && !f->is_repeated()) {
      throw ConfigError(where + ": " + at + ": '" + name + "' is not a list and cannot be indexed");
    }
    const pb::Reflection* refl = msg->GetReflection();
    const bool is_message = f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
    if (dot == std::string::npos) {
      if (is_message && step.index) {
        throw ConfigError(where + ": " + at + " is a section: set one of its fields (" + at +
                          ".field=value)");
      }
      if (f->is_repeated() && step.index) {
        // "a.b[i]=v" replaces (or, at i == size, appends) one element of a list of values.
        const int size = refl->FieldSize(*msg, f);
        if (*step.index > static_cast<std::size_t>(size)) {
          throw ConfigError(OutOfRange(where, at, *step.index, size));
        }
        std::vector<std::string> items;
        for (int j = 0; j < size; ++j) {
          std::string item;
          pb::TextFormat::PrintFieldValueToString(*msg, f, j, &item);
          items.push_back(std::move(item));
        }
        const bool bare_string =
            f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING &&
            !(value.size() >= 2 && value.front() == '"' && value.back() == '"');
        std::string item = value;
        if (bare_string) {
          item = "\"";
          for (const char c : value)
            item += (c == '"' || c == '\\') ? std::string{'\\', c} : std::string{c};
          item += "\"";
        }
        if (*step.index == static_cast<std::size_t>(size)) {
          items.push_back(item);
        } else {
          items[*step.index] = item;
        }
        SetList(msg, f, items, where, path, value);
      } else if (f->is_repeated()) {
        // "a.b=1,2,3" replaces the whole list.
        std::vector<std::string> items;
        std::stringstream list(value);
        std::string item;
        while (std::getline(list, item, ',')) items.push_back(item);
        SetList(msg, f, items, where, path, value);
      } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
        // Strings may be given bare (sharing.strategy=equal) or quoted.
        const bool quoted = value.size() >= 2 && value.front() == '"' && value.back() == '"';
        refl->SetString(msg, f, quoted ? value.substr(1, value.size() - 2) : value);
      } else if (!pb::TextFormat::ParseFieldValueFromString(value, f, msg)) {
        throw ConfigError(
            where + ": cannot parse '" + value + "' as " + f->type_name() + " for " + path +
            (f->enum_type() != nullptr ? " (valid: " + EnumNames(f->enum_type()) + ")" : ""));
      }
      return;
    }
    if (!is_message) throw ConfigError(where + ": '" + name + "' is not a section");
    if (f->is_repeated()) {
      // A list of sections is entered by index; index == size appends a new entry.
      if (!step.index) {
        throw ConfigError(where + ": " + at + " is a list of sections: index it (" + at + "[0]." +
                          path.substr(dot + 1) + ")");
      }
      const int size = refl->FieldSize(*msg, f);
      if (*step.index > static_cast<std::size_t>(size)) {
        throw ConfigError(OutOfRange(where, at, *step.index, size));
      }
      msg = *step.index == static_cast<std::size_t>(size)
                ? refl->AddMessage(msg, f)
                : refl->MutableRepeatedMessage(msg, f, static_cast<int>(*step.index));
    } else {
      msg = refl->MutableMessage(msg, f);
    }
    start = dot + 1;
  }
}

void CheckConfig(const Config& config, const std::string& where, Deployment deployment) {
  CheckMessage(config, "", Locator{where, nullptr});
  CheckLaunchKinds(config, Locator{where, nullptr});
  CheckCrossFields(config, where);
  CheckDeployment(config, deployment, Locator{where, nullptr});
}

}  // namespace brids::config
