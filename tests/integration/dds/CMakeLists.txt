# Multi-process DDS tests over loopback (domain ids 190..199; with 100 participants per domain, ids above 231 overflow the UDP port range).
# The independent reader: plain C against the generated wire types and the Cyclone C API.
brids_executable(brids_independent_reader SOURCES independent_reader.c DEPS brids_wire)

brids_test(brids_dds_integration_tests
  SOURCES dds_processes_test.cpp
  DEPS brids_dds LABEL integration TIMEOUT 120)
add_dependencies(brids_dds_integration_tests brids_dds_probe brids_independent_reader)
