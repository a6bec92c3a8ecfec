# idl/: the contracts at the bottom of the import graph.
#  - brids_config: the protobuf configuration schema and its loader (no DDS)
#  - brids_record_proto: on-disk records (saved policies, logs), protobuf
#  - brids_core:   geometry conventions, seeded random streams, reading a whole file and
#                  writing a set of ids as runs ("1-3"),
#                  shared by every library

set(BRIDS_CONFIG_PROTOS
  config/options.proto config/world.proto config/learning.proto config/coordination.proto
  config/experiment.proto config/runtime.proto config/perception.proto config/bridge.proto
  config/security.proto config/web.proto
  config/brids_config.proto)

brids_proto_library(brids_config_proto PROTOS ${BRIDS_CONFIG_PROTOS})

brids_library(brids_config SOURCES config/config_loader.cpp config/config_reference.cpp
  DEPS brids_config_proto brids_core)
brids_executable(brids_config_reference SOURCES config/config_reference_main.cpp
  DEPS brids_config)

brids_library(brids_core SOURCES core/random_stream.cpp core/file_bytes.cpp core/id_runs.cpp DEPS Eigen3::Eigen)

brids_test(brids_idl_unit_tests
  SOURCES config/config_loader_test.cpp config/config_reference_test.cpp
          core/random_stream_test.cpp core/geometry_test.cpp core/file_bytes_test.cpp
  DEPS brids_config brids_core LABEL unit)

add_subdirectory(record)
add_subdirectory(wire)
add_subdirectory(dds)
