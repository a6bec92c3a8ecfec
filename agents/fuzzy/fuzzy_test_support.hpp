// Test helpers shared by the fuzzy unit tests (test code only).
#pragma once

#include <fl/Headers.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "agents/fuzzy/fuzzy_system.hpp"
#include "idl/core/file_bytes.hpp"

namespace brids::fuzzy::testing {

inline std::filesystem::path ShippedFis(const std::string& name) {
  return std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "fuzzy" / name;
}

inline std::string ReadText(const std::filesystem::path& path) {
  return ReadFileBytes(path).value_or("");
}

// A file in the temp directory holding 'text', removed when the object goes away.
class TempFis {
 public:
  TempFis(const std::string& tag, const std::string& text)
      : path_(std::filesystem::temp_directory_path() /
              ("brids_fuzzy_" + tag + "_" + std::to_string(::getpid()) + ".fis")) {
    std::ofstream(path_, std::ios::binary) << text;
  }
  ~TempFis() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempFis(const TempFis&) = delete;
  TempFis& operator=(const TempFis&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Where a term is fully true: a triangle's peak, the middle of a trapezoid's plateau.
inline double Peak(const fl::Term& term) {
  if (const auto* tri = dynamic_cast<const fl::Triangle*>(&term)) return tri->getVertexB();
  if (const auto* trap = dynamic_cast<const fl::Trapezoid*>(&term)) {
    return 0.5 * (trap->getVertexB() + trap->getVertexC());
  }
  return fl::nan;
}

// The vertices of every term of 'v', plus its range ends.
inline std::vector<double> Vertices(const fl::Variable& v) {
  std::vector<double> xs{v.getMinimum(), v.getMaximum()};
  for (const fl::Term* term : v.terms()) {
    std::istringstream params(term->parameters());
    for (double x; params >> x;) xs.push_back(x);
  }
  return xs;
}

}  // namespace brids::fuzzy::testing
