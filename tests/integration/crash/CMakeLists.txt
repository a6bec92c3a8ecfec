# Crash scenarios over real processes (brids_launch, the nodes; SIGKILL mid-episode),
# loopback-only, domain ids 90..99.
brids_test(brids_crash_integration_tests SOURCES crash_test.cpp
  DEPS brids_lockstep_support brids_policy_file brids_coordination LABEL integration TIMEOUT 300)
add_dependencies(brids_crash_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_tracker brids_inprocess)
# A robot out of view and a silent agent in REAL_TIME (a stand-in pose source in the test):
# every episode ends, the run goes on. Domain ids 118..122.
brids_test(brids_lost_robot_integration_tests SOURCES lost_robot_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200)
add_dependencies(brids_lost_robot_integration_tests brids_launch brids_agent brids_coordinator)
