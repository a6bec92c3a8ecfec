# A frame writer that is alive but stalls, and an e-stop longer than the stall deadline
# (runtime.frame_stall_timeout_s), over real agent and coordinator processes in REAL_TIME;
# the frame writer is a stand-in in the test (not the simulator). Domain ids 186..188.
brids_test(brids_stall_integration_tests SOURCES stall_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200)
add_dependencies(brids_stall_integration_tests brids_launch brids_agent brids_coordinator)
