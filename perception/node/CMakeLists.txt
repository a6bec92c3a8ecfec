# perception/node/: the tracker and viewer as DDS nodes (thin adapters over the perception
# libraries). See perception/README.md.
brids_library(brids_perception_wire SOURCES pose_wire.cpp
  DEPS brids_perception_tracker brids_perception_render brids_dds)

brids_library(brids_tracker_node SOURCES tracker_node.cpp
  DEPS brids_perception_wire brids_perception_tracker brids_perception_render brids_episode_tally
    brids_dds)
brids_executable(brids_tracker SOURCES tracker_main.cpp DEPS brids_tracker_node)

brids_library(brids_perception_viewer SOURCES arena_view.cpp DEPS brids_config_proto brids_core ${OpenCV_LIBS})
brids_library(brids_frame_assembly SOURCES frame_assembly.cpp DEPS brids_wire_types)
brids_test(brids_frame_assembly_tests SOURCES frame_assembly_test.cpp DEPS brids_frame_assembly
  LABEL unit)
brids_library(brids_viewer_node SOURCES viewer_node.cpp
  DEPS brids_perception_viewer brids_perception_wire brids_frame_assembly brids_dds ${OpenCV_LIBS})
brids_executable(brids_viewer SOURCES viewer_main.cpp DEPS brids_viewer_node)
