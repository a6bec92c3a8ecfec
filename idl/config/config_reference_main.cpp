// brids_config_reference: prints the configuration reference (Markdown) generated from the
// schema. `./brids exec brids_config_reference > docs/CONFIG.md` regenerates the committed file.
#include <cstdio>
#include <cstring>

#include "idl/config/config_reference.hpp"

int main(int argc, char** argv) {
  if (argc > 1) {
    if (std::strcmp(argv[1], "--help") != 0 && std::strcmp(argv[1], "-h") != 0) {
      std::fprintf(stderr, "brids_config_reference: unexpected argument '%s' (it takes none)\n",
                   argv[1]);
      return 2;
    }
    std::fputs(
        "usage: brids_config_reference > docs/CONFIG.md\n"
        "Prints the configuration reference generated from idl/config/*.proto.\n"
        "Examples:\n"
        "  brids_config_reference > docs/CONFIG.md\n"
        "  brids_config_reference | grep -A3 observers\n"
        "Exit codes: 0 printed; 2 any argument but --help.\n",
        stdout);
    return 0;
  }
  std::fputs(brids::config::ConfigReferenceMarkdown().c_str(), stdout);
  return 0;
}
