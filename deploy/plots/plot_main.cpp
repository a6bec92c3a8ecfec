// brids_plot: figures from CSV files written by BRIDS runs.
//   brids_plot episodes out/main/episodes.csv out/main/episodes.png
//   brids_plot study out/study docs/figures
// Exit codes: 0 written; 2 bad command line; 1 the figure could not be drawn.
#include <iostream>
#include <string>

#include "deploy/plots/plots.hpp"

int main(int argc, char** argv) {
  const std::string usage =
      "usage: brids_plot episodes EPISODES_CSV PNG | brids_plot study CSV_DIR OUT_DIR\n";
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  if (argc != 4) {
    std::cerr << usage;
    return 2;
  }
  const std::string what = argv[1];
  try {
    if (what == "episodes") {
      brids::plots::PlotRunEpisodes(argv[2], argv[3]);
      std::cout << "wrote " << argv[3] << "\n";
    } else if (what == "study") {
      for (const auto& png : brids::plots::PlotStudy(argv[2], argv[3])) {
        std::cout << "wrote " << png.string() << "\n";
      }
    } else {
      std::cerr << "error: unknown figure kind '" << what << "'\n" << usage;
      return 2;
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
