# A writer that is not an agent on brids/action during a lockstep run (domain ids 128..129), and
# one writing agent-shaped statistics on the coordinator's inputs (domain 162).
# The intruder: plain C against the generated wire types and the Cyclone C API.
brids_executable(brids_action_intruder SOURCES action_intruder.c DEPS brids_wire)

brids_test(brids_intruder_integration_tests SOURCES intruder_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 240)
add_dependencies(brids_intruder_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_action_intruder)
