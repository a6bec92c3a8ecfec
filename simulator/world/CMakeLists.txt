# simulator/world/: arena, walls and contacts, insect models, the one step function.
# The episode tally (arrival, mean distance, end of episode) is its own library: the tracker
# node tallies the tracked insect with it without linking the world.
brids_library(brids_episode_tally SOURCES episode_tally.cpp DEPS brids_config_proto brids_core)

brids_library(brids_world
  SOURCES world.cpp
  DEPS brids_episode_tally brids_kinematics brids_config brids_core)

brids_test(brids_world_unit_tests
  SOURCES world_test.cpp
  DEPS brids_world LABEL unit)

brids_executable(brids_world_bench
  SOURCES world_bench.cpp
  DEPS benchmark::benchmark brids_world)
