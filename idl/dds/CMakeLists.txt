# idl/dds/: the typed C++ layer over the Cyclone DDS C API and the node runtime.
brids_library(brids_dds
  SOURCES wire_traits.cpp qos_profiles.cpp entities.cpp cyclone_xml.cpp node_runtime.cpp
    sample_checks.cpp frame_poses.cpp frame_writer.cpp estop.cpp raw_cdr.cpp writer_liveness.cpp step_delivery.cpp
    shared_memory.cpp
  DEPS brids_wire CycloneDDS::ddsc brids_config spdlog::spdlog CLI11::CLI11 Threads::Threads)

# Unit tests use domain ids 200..229 (reserved for idl/dds); writer_liveness_test 126..127, 143, 185.
brids_test(brids_dds_unit_tests
  SOURCES entities_test.cpp cyclone_xml_test.cpp sample_checks_test.cpp frame_poses_test.cpp frame_writer_test.cpp estop_test.cpp
          writer_liveness_test.cpp participant_limit_test.cpp
  DEPS brids_dds LABEL unit)

# StepDelivery (listener delivery): domain id 3.
brids_test(brids_step_delivery_tests SOURCES step_delivery_test.cpp DEPS brids_dds LABEL unit
  RESOURCE_LOCK dds_domain_3)

# A tiny real node on the runtime (publishes every topic); used by integration tests.
brids_executable(brids_dds_probe SOURCES probe_main.cpp DEPS brids_dds)

# Raw CDR over loopback: domains 138..139.
brids_test(brids_dds_raw_cdr_tests SOURCES raw_cdr_test.cpp DEPS brids_dds LABEL unit
  RESOURCE_LOCK dds_domains_138_139)
