# agents/formation/: the G-I-S-T formation demo (thesis fig. 4.8): letters, optimal assignment,
# separation rule and controller (a plain library), and its node.
brids_library(brids_formation_control
  SOURCES letters.cpp assignment.cpp separation.cpp formation.cpp
  DEPS brids_core)
brids_test(brids_formation_unit_tests SOURCES formation_test.cpp
  DEPS brids_formation_control brids_kinematics LABEL unit)
brids_library(brids_formation_node SOURCES formation_node.cpp
  DEPS brids_formation_control brids_dds brids_kinematics)
brids_executable(brids_formation SOURCES formation_main.cpp DEPS brids_formation_node)
