# agents/node/: the agent node (one learner per participant, one or several per process), its
# episode phases, the learning <-> wire conversions the coordinator node shares, and saved
# policies (evaluation mode, end-of-run tables).
brids_library(brids_learning_wire SOURCES learning_wire.cpp DEPS brids_learning brids_dds)
brids_library(brids_policy_file SOURCES policy_file.cpp
  DEPS brids_learning brids_record_proto brids_durable_file brids_core)
brids_library(brids_observation_tally SOURCES observation_tally.cpp)
brids_library(brids_agent_ids SOURCES agent_ids.cpp DEPS brids_core)
brids_library(brids_agent_phase SOURCES agent_phase.cpp)
# Per-host partial sums of the learners' tables (sharing.partial_sums).
brids_library(brids_partial_sum SOURCES partial_sum.cpp DEPS brids_learning brids_core)
brids_library(brids_partial_sum_wire SOURCES partial_sum_wire.cpp
  DEPS brids_partial_sum brids_learning_wire brids_dds)
brids_library(brids_agent_node SOURCES agent_node.cpp agent_host.cpp action_batch.cpp
  DEPS brids_partial_sum_wire brids_learning_wire brids_policy_file brids_observation_tally brids_agent_ids
  brids_agent_phase brids_dds)
brids_executable(brids_agent SOURCES agent_main.cpp DEPS brids_agent_node)
brids_test(brids_learning_wire_unit_tests SOURCES learning_wire_test.cpp
  DEPS brids_learning_wire LABEL unit)
brids_test(brids_policy_file_unit_tests SOURCES policy_file_test.cpp
  DEPS brids_policy_file LABEL unit)
brids_test(brids_observation_tally_unit_tests SOURCES observation_tally_test.cpp
  DEPS brids_observation_tally LABEL unit)
brids_test(brids_agent_ids_unit_tests SOURCES agent_ids_test.cpp
  DEPS brids_agent_ids LABEL unit)
brids_test(brids_agent_phase_unit_tests SOURCES agent_phase_test.cpp
  DEPS brids_agent_phase LABEL unit)
