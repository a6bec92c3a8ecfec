# idl/dds/: the typed C++ layer over the Cyclone DDS C API and the node runtime.
brids_library(brids_dds
  SOURCES wire_traits.cpp qos_profiles.cpp entities.cpp cyclone_xml.cpp node_runtime.cpp
    sample_checks.cpp estop.cpp raw_cdr.cpp "${CMAKE_CURRENT_BINARY_DIR}/wire_idl_text.cpp"
  DEPS brids_wire CycloneDDS::ddsc brids_config spdlog::spdlog CLI11::CLI11 Threads::Threads)

# WireIdlText(): idl/wire/brids.idl embedded at build time (raw_cdr.hpp).
add_custom_command(
  OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/wire_idl_text.cpp"
  COMMAND "${CMAKE_COMMAND}" -DINPUT="${PROJECT_SOURCE_DIR}/idl/wire/brids.idl"
          -DOUTPUT="${CMAKE_CURRENT_BINARY_DIR}/wire_idl_text.cpp"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/raw_cdr_embed.cmake"
  DEPENDS "${PROJECT_SOURCE_DIR}/idl/wire/brids.idl" raw_cdr_embed.cmake
  COMMENT "Embedding idl/wire/brids.idl")

# Unit tests use domain ids 200..229 (reserved for idl/dds).
brids_test(brids_dds_unit_tests
  SOURCES entities_test.cpp cyclone_xml_test.cpp sample_checks_test.cpp estop_test.cpp
  DEPS brids_dds LABEL unit)

# A tiny real node on the runtime (publishes every topic); used by integration tests.
brids_executable(brids_dds_probe SOURCES probe_main.cpp DEPS brids_dds)

# Raw CDR over loopback: domains 138..139.
brids_test(brids_dds_raw_cdr_tests SOURCES raw_cdr_test.cpp DEPS brids_dds LABEL unit
  RESOURCE_LOCK dds_domains_138_139)
