# idl/record/: what BRIDS writes to disk: saved policies and checkpoints (protobuf), the MCAP
# library of the recordings (mcap/), and the durable-file layer (atomic replacement,
# checksummed frames); no DDS. log.proto is the frozen format of the old session logs, read
# only by brids_log_convert (deploy/recorder/legacy_log.hpp).
find_package(ZLIB REQUIRED)

brids_proto_library(brids_record_proto PROTOS policy.proto log.proto checkpoint.proto)
brids_library(brids_durable_file SOURCES durable_file.cpp PRIVATE_DEPS ZLIB::ZLIB brids_core)
brids_test(brids_durable_file_unit_tests SOURCES durable_file_test.cpp
  DEPS brids_durable_file LABEL unit)
add_subdirectory(mcap)
