# idl/record/mcap/: MCAP files written and read by the project itself (no DDS): see README.md.
find_package(zstd REQUIRED)
brids_library(brids_mcap SOURCES records.cpp writer.cpp reader.cpp
  PRIVATE_DEPS ZLIB::ZLIB zstd::libzstd_shared brids_core)
brids_test(brids_mcap_unit_tests SOURCES mcap_test.cpp DEPS brids_mcap LABEL unit)
