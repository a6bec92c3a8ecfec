# Per-host partial sums (sharing.partial_sums) over real processes on loopback: domain ids 5..8.
brids_test(brids_partial_sums_integration_tests SOURCES partial_sums_test.cpp
  DEPS brids_lockstep_support brids_coordination LABEL integration TIMEOUT 300)
add_dependencies(brids_partial_sums_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator)
