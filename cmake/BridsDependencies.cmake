# Third-party packages, all from Debian 12 (see README "Quick start"; ./brids installs them).
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CycloneDDS REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio video calib3d aruco highgui)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)

# fuzzylite 6 ships no CMake package in Debian: import it by hand.
find_path(FUZZYLITE_INCLUDE_DIR fl/Headers.h REQUIRED)
find_library(FUZZYLITE_LIBRARY fuzzylite REQUIRED)
add_library(fuzzylite::fuzzylite UNKNOWN IMPORTED)
set_target_properties(fuzzylite::fuzzylite PROPERTIES
  IMPORTED_LOCATION "${FUZZYLITE_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${FUZZYLITE_INCLUDE_DIR}"
  # fuzzylite's headers trigger -Wshadow etc.; treat them as system headers.
  INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${FUZZYLITE_INCLUDE_DIR}")
