# perception/node/: the tracker and viewer as DDS nodes (thin adapters over the perception
# libraries). See perception/README.md.
brids_library(brids_perception_wire SOURCES pose_wire.cpp
  DEPS brids_perception_tracker brids_perception_render brids_dds)

brids_library(brids_tracker_node SOURCES tracker_node.cpp
  DEPS brids_perception_wire brids_perception_tracker brids_perception_render brids_world brids_dds)
brids_executable(brids_tracker SOURCES tracker_main.cpp DEPS brids_tracker_node)
