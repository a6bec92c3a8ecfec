# Crash scenarios over real processes (brids_launch, the nodes; SIGKILL mid-episode),
# loopback-only, domain ids 90..99.
brids_test(brids_crash_integration_tests SOURCES crash_test.cpp
  DEPS brids_lockstep_support brids_policy_file brids_coordination LABEL integration TIMEOUT 300)
add_dependencies(brids_crash_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_tracker brids_inprocess)
