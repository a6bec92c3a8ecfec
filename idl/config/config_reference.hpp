// The configuration reference, generated from the schema itself (idl/config/*.proto and their
// `(spec)` annotations): every section of brids.config.Config, every field with its type,
// default, range, unit and help line, every enum's values. docs/CONFIG.md is this text;
// `brids_config_reference` prints it and a unit test keeps the committed file in step.
#pragma once

#include <string>

namespace brids::config {

// Markdown: one table per message, in the order the schema nests them.
std::string ConfigReferenceMarkdown();

}  // namespace brids::config
