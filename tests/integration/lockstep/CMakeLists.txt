# Lockstep scenarios over real processes (brids_launch, the nodes), loopback-only, domain ids
# 100..139; the network-namespace scenario needs root (it skips otherwise).
brids_library(brids_lockstep_support SOURCES lockstep_support.cpp
  DEPS brids_dds brids_episode_runner)
target_compile_definitions(brids_lockstep_support PRIVATE BRIDS_BINARY_DIR="${PROJECT_BINARY_DIR}")
brids_executable(brids_lockstep_collector SOURCES collector_main.cpp
  DEPS brids_lockstep_support)

brids_test(brids_lockstep_integration_tests SOURCES lockstep_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200)
add_dependencies(brids_lockstep_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator)
brids_test(brids_lockstep_netns_tests SOURCES netns_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200)
add_dependencies(brids_lockstep_netns_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_lockstep_collector)

# Real-time, free-run and evaluation scenarios: domain ids 60..79.
brids_test(brids_freerun_integration_tests SOURCES freerun_test.cpp
  DEPS brids_lockstep_support brids_kinematics LABEL integration TIMEOUT 120)
add_dependencies(brids_freerun_integration_tests brids_simulator)
brids_test(brids_realtime_integration_tests SOURCES realtime_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200)
add_dependencies(brids_realtime_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator)
brids_test(brids_evaluation_integration_tests SOURCES evaluation_test.cpp
  DEPS brids_lockstep_support brids_policy_file LABEL integration TIMEOUT 300)
add_dependencies(brids_evaluation_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_inprocess)

# Several learners per process (brids_agent --agent-ids): domain ids 167..169 and 9 (100
# learners).
brids_test(brids_lockstep_multi_learner_tests SOURCES multi_learner_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 300)
add_dependencies(brids_lockstep_multi_learner_tests
  brids_launch brids_agent brids_simulator brids_coordinator)

# Listener delivery (runtime.delivery LISTENER), one and three learners per process, WAITSET,
# and a writer that must not wait for a stopped reader: domain ids 1..4 (3 shared with
# idl/dds's brids_step_delivery_tests).
brids_test(brids_lockstep_listener_tests SOURCES listener_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 300 RESOURCE_LOCK dds_domain_3)
add_dependencies(brids_lockstep_listener_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_lockstep_collector)

# One action datagram per agent process and frame, counted by independent equipment: an
# LD_PRELOAD library (C, the RTPS wire format only) logging the writers of every datagram the
# simulator receives. Domain id 184.
add_library(brids_rtps_datagram_log MODULE rtps_datagram_log.c)
target_link_libraries(brids_rtps_datagram_log PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
_brids_setup(brids_rtps_datagram_log)
brids_test(brids_action_datagram_tests SOURCES action_datagram_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200)
target_compile_definitions(brids_action_datagram_tests PRIVATE
  BRIDS_RTPS_LOG_LIBRARY="$<TARGET_FILE:brids_rtps_datagram_log>")
add_dependencies(brids_action_datagram_tests brids_rtps_datagram_log
  brids_launch brids_agent brids_simulator brids_coordinator)
