#include "idl/config/config_reference.hpp"

#include <google/protobuf/descriptor.h>

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "idl/config/brids_config.pb.h"
#include "idl/config/config_loader.hpp"
#include "idl/config/options.pb.h"

namespace brids::config {
namespace {

namespace pb = google::protobuf;

std::string Number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string TypeName(const pb::FieldDescriptor* f) {
  std::string type;
  switch (f->type()) {
    case pb::FieldDescriptor::TYPE_MESSAGE:
      type = "section `" + f->message_type()->name() + "`";
      break;
    case pb::FieldDescriptor::TYPE_ENUM:
      type = "enum `" + f->enum_type()->name() + "`";
      break;
    default:
      type = f->type_name();
  }
  return f->is_repeated() ? "list of " + type : type;
}

std::string Default(const pb::FieldDescriptor* f) {
  if (f->is_repeated() || f->type() == pb::FieldDescriptor::TYPE_MESSAGE) return "";
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return Number(f->default_value_double());
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return Number(f->default_value_float());
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return std::to_string(f->default_value_int32());
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return std::to_string(f->default_value_int64());
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return std::to_string(f->default_value_uint32());
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return std::to_string(f->default_value_uint64());
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return f->default_value_bool() ? "true" : "false";
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return f->default_value_enum()->name();
    case pb::FieldDescriptor::CPPTYPE_STRING:
      return f->default_value_string().empty() ? "" : "\"" + f->default_value_string() + "\"";
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      return "";
  }
  return "";
}

std::string Range(const FieldSpec& spec) {
  std::string range;
  if (spec.has_min() && spec.has_max()) {
    range = Number(spec.min()) + " … " + Number(spec.max());
  } else if (spec.has_min()) {
    range = "≥ " + Number(spec.min());
  } else if (spec.has_max()) {
    range = "≤ " + Number(spec.max());
  }
  if (!spec.unit().empty()) range += (range.empty() ? "" : " ") + spec.unit();
  if (spec.required()) range += (range.empty() ? "" : ", ") + std::string("required");
  if (spec.nonempty()) range += (range.empty() ? "" : ", ") + std::string("not empty");
  return range;
}

// Table cells must not contain '|' or line breaks.
std::string Cell(std::string text) {
  for (char& c : text) {
    if (c == '|') c = '/';
    if (c == '\n') c = ' ';
  }
  return text;
}

void Section(std::ostringstream& out, const pb::Descriptor* d, const std::string& path,
             std::set<const pb::Descriptor*>& seen, std::vector<const pb::EnumDescriptor*>& enums) {
  out << "\n### `" << (path.empty() ? "(top level)" : path) << "` — " << d->name() << "\n\n"
      << "| field | type | default | range, unit | meaning |\n|---|---|---|---|---|\n";
  std::vector<std::pair<const pb::Descriptor*, std::string>> children;
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const FieldSpec& field_spec = f->options().GetExtension(brids::config::spec);
    std::string range = Range(field_spec);
    if (IsConfigPath(f))
      range += (range.empty() ? "" : ", ") + std::string("path (its file's folder)");
    out << "| `" << f->name() << "` | " << TypeName(f) << " | " << Cell(Default(f)) << " | "
        << Cell(range) << " | " << Cell(field_spec.help()) << " |\n";
    if (f->type() == pb::FieldDescriptor::TYPE_MESSAGE && seen.insert(f->message_type()).second) {
      children.emplace_back(f->message_type(), (path.empty() ? "" : path + ".") + f->name());
    }
    if (f->type() == pb::FieldDescriptor::TYPE_ENUM) {
      bool known = false;
      for (const auto* e : enums) known = known || e == f->enum_type();
      if (!known) enums.push_back(f->enum_type());
    }
  }
  for (const auto& [child, child_path] : children) Section(out, child, child_path, seen, enums);
}

}  // namespace

std::string ConfigReferenceMarkdown() {
  std::ostringstream out;
  out << "# Configuration reference\n\n"
      << "Generated from the schema (`idl/config/*.proto`) by `./brids exec "
         "brids_config_reference`; a unit test fails when this file and the schema differ.\n"
      << "A deployment file is one `brids.config.Config` in protobuf text format; every field "
         "left out takes its default. Override any field with `--set dotted.path=value`.\n"
      << "\n**Paths.** A field marked *path (its file's folder)* names a file or folder; a "
         "relative one resolves against the folder of the config file that states it: a `base:` "
         "file's paths stay the base's wherever the amending file is (the loader rewrites them "
         "when it merges: unchanged when both files share a folder, else absolute), and a "
         "schema default (`../fuzzy/reward.fis`) counts as stated by the first file of the base "
         "chain (the one without `base:`), so a copy of a shipped config in another folder that "
         "names its shipped base still finds `deploy/fuzzy/`. A `--set` value resolves against "
         "the folder of the file given with `--config`. `base:` itself is relative to the file "
         "that names it; a base that is not there is refused naming both files and the folder "
         "looked in (there is no search path). `run.out_dir` and "
         "`learning.evaluation.policy_file` are the program's: relative to the working "
         "directory.\n";
  std::set<const pb::Descriptor*> seen{Config::descriptor()};
  std::vector<const pb::EnumDescriptor*> enums;
  Section(out, Config::descriptor(), "", seen, enums);
  out << "\n## Enums\n";
  for (const auto* e : enums) {
    out << "\n`" << e->full_name().substr(std::string("brids.config.").size()) << "`: ";
    for (int i = 0; i < e->value_count(); ++i) {
      out << (i == 0 ? "" : ", ") << "`" << e->value(i)->name() << "`";
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace brids::config
