# DDS Security scenarios over real processes (deploy/security/make_certs.sh, brids_launch),
# loopback only, domain ids 145..148, 149 and 159.
find_package(nlohmann_json 3 REQUIRED)  # the live view's /api/state
brids_test(brids_security_integration_tests SOURCES security_test.cpp
  DEPS brids_lockstep_support brids_epuck_emulation brids_launcher nlohmann_json::nlohmann_json
    LABEL integration
  TIMEOUT 300)
add_dependencies(brids_security_integration_tests brids_launch brids_agent brids_simulator
  brids_coordinator brids_lockstep_collector brids_dds_probe brids_bridge brids_tracker
  brids_epuck_emulator brids_web)
