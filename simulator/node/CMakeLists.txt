# simulator/node/: the simulator as a DDS node (a thin adapter over brids_world) and its episode
# phases (a plain library, unit-tested without DDS).
brids_library(brids_simulator_phase SOURCES simulator_phase.cpp)
brids_library(brids_simulator_node SOURCES simulator_node.cpp
  DEPS brids_simulator_phase brids_world brids_dds)
brids_executable(brids_simulator SOURCES simulator_main.cpp DEPS brids_simulator_node)
brids_test(brids_simulator_phase_unit_tests SOURCES simulator_phase_test.cpp
  DEPS brids_simulator_phase LABEL unit)
