# agents/teleop/: the human operator's keyboard console (thesis fig. 4.19): key decoding, the
# operator state machine and raw terminal handling (a plain library), and its node.
brids_library(brids_teleop_console SOURCES keys.cpp operator.cpp terminal.cpp DEPS brids_core)
brids_test(brids_teleop_unit_tests SOURCES teleop_test.cpp DEPS brids_teleop_console util LABEL unit)
brids_library(brids_teleop_node SOURCES teleop_node.cpp operator_bus.cpp
  DEPS brids_teleop_console brids_dds brids_kinematics)
brids_executable(brids_teleop SOURCES teleop_main.cpp DEPS brids_teleop_node)
