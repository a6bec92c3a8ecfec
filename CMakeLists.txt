cmake_minimum_required(VERSION 3.25)
# C is enabled because idlc emits C for the DDS wire types.
project(brids VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

option(BRIDS_WERROR "Treat warnings as errors in project code" ON)
option(BRIDS_SANITIZE "Build with address+undefined sanitizers" OFF)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(BridsTargets)
include(BridsDependencies)

enable_testing()
include(GoogleTest)

# Every import points down: idl at the bottom, deploy (composition root) at the top.
add_subdirectory(idl)
add_subdirectory(simulator)
add_subdirectory(agents)
add_subdirectory(coordinator)
add_subdirectory(perception)
add_subdirectory(bridge)
add_subdirectory(deploy)
add_subdirectory(tests)

brids_finalize_test_targets()
