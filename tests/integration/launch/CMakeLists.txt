# brids_launch as shipped, over real processes: bad inputs end the run within 30 s with one line
# naming the cause; the coordinator killed mid-run is restarted by the shipped restart policy
# and resumes, the tracker likewise; a coordinator whose deployment does not come up exits at
# runtime.start_timeout_s. Loopback-only, domain ids 123..125, 201, 161. RUN_SERIAL: a whole
# deployment per case.
brids_test(brids_launch_integration_tests SOURCES launch_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200 RUN_SERIAL)
add_dependencies(brids_launch_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_tracker brids_inprocess)
