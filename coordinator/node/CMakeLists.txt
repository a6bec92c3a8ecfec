# coordinator/node/: the coordinator as a DDS node: the phases of brids_coordination's
# CoordinatorPhaseMachine over the bus (readers, writers, waits), its bookkeeping the library's.
brids_library(brids_coordinator_node SOURCES coordinator_node.cpp
  DEPS brids_coordination brids_learning_wire brids_partial_sum_wire brids_dds)
brids_executable(brids_coordinator SOURCES coordinator_main.cpp DEPS brids_coordinator_node)
