# simulator/node/: the simulator as a DDS node (a thin adapter over brids_world).
brids_library(brids_simulator_node SOURCES simulator_node.cpp DEPS brids_world brids_dds)
brids_executable(brids_simulator SOURCES simulator_main.cpp DEPS brids_simulator_node)
