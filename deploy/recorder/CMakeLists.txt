# deploy/recorder/: recordings (MCAP, session.hpp: written and read, every message decoded with
# Cyclone's own CDR code), the CSV export, the recorder and replay nodes, and the converter of
# the old protobuf session logs.
brids_library(brids_session SOURCES session.cpp csv_export.cpp
  DEPS brids_mcap brids_dds brids_config_proto brids_core)
brids_test(brids_session_unit_tests SOURCES session_test.cpp legacy_log_test.cpp
  DEPS brids_session brids_legacy_log LABEL unit)

brids_library(brids_recorder_nodes SOURCES recorder_node.cpp replay_node.cpp
  DEPS brids_session brids_dds)
brids_executable(brids_recorder SOURCES recorder_main.cpp DEPS brids_recorder_nodes)
brids_executable(brids_replay SOURCES replay_main.cpp DEPS brids_recorder_nodes)
brids_executable(brids_export SOURCES export_main.cpp DEPS brids_session CLI11::CLI11)

# The protobuf session log of earlier releases (idl/record/log.proto), read only by the
# converter: brids_log_convert OLD.log NEW.mcap.
brids_library(brids_legacy_log SOURCES legacy_log.cpp
  DEPS brids_session brids_record_proto brids_durable_file brids_core)
brids_executable(brids_log_convert SOURCES log_convert_main.cpp
  DEPS brids_legacy_log CLI11::CLI11)
