# simulator/world/: arena, walls and contacts, insect models, the one step function.
brids_library(brids_world
  SOURCES world.cpp episode_tally.cpp
  DEPS brids_kinematics brids_config brids_core)

brids_test(brids_world_unit_tests
  SOURCES world_test.cpp
  DEPS brids_world LABEL unit)

brids_executable(brids_world_bench
  SOURCES world_bench.cpp
  DEPS benchmark::benchmark brids_world)
