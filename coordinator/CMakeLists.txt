# coordinator/: expertise measures, merge strategies, episode orchestration (and its node).
brids_library(brids_coordination
  SOURCES expertise.cpp merge.cpp coordinator.cpp sharing_window.cpp episode_report.cpp
    checkpoint.cpp episode_collection.cpp frame_stall.cpp agent_writers.cpp coordinator_phase.cpp
    coordinator_lines.cpp
  DEPS brids_learning brids_partial_sum brids_fuzzy brids_config brids_core brids_record_proto brids_durable_file)

brids_test(brids_coordination_unit_tests
  SOURCES merge_test.cpp expertise_test.cpp sharing_window_test.cpp checkpoint_test.cpp
    episode_report_test.cpp episode_collection_test.cpp agent_writers_test.cpp
    coordinator_phase_test.cpp coordinator_lines_test.cpp partial_merge_test.cpp
  DEPS brids_coordination LABEL unit)

add_subdirectory(node)
