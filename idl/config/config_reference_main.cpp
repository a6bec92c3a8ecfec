// brids_config_reference: prints the configuration reference (Markdown) generated from the
// schema. `./brids exec brids_config_reference > docs/CONFIG.md` regenerates the committed file.
#include <cstdio>
#include <cstring>

#include "idl/config/config_reference.hpp"

int main(int argc, char** argv) {
  if (argc > 1) {
    const bool help = std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0;
    std::fprintf(help ? stdout : stderr,
                 "usage: brids_config_reference > docs/CONFIG.md\n"
                 "Prints the configuration reference generated from idl/config/*.proto.\n");
    return help ? 0 : 2;
  }
  std::fputs(brids::config::ConfigReferenceMarkdown().c_str(), stdout);
  return 0;
}
