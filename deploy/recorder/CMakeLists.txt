# deploy/recorder/: the session log (format library without DDS), the recorder and replay
# nodes, and the CSV export.
brids_library(brids_record_log SOURCES log_format.cpp log_export.cpp
  DEPS brids_record_proto brids_durable_file brids_config_proto brids_core)
brids_test(brids_record_log_unit_tests SOURCES log_format_test.cpp
  DEPS brids_record_log LABEL unit)

brids_library(brids_recorder_nodes SOURCES recorder_node.cpp replay_node.cpp
  DEPS brids_record_log brids_dds)
brids_executable(brids_recorder SOURCES recorder_main.cpp DEPS brids_recorder_nodes)
brids_executable(brids_replay SOURCES replay_main.cpp DEPS brids_recorder_nodes)
brids_executable(brids_export SOURCES export_main.cpp DEPS brids_record_log CLI11::CLI11)
