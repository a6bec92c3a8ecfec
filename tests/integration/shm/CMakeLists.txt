# runtime.network.shared_memory (iceoryx, idl/dds/shared_memory.hpp): a node without RouDi fails
# fast; brids_launch starts RouDi, stops it last (also on SIGINT), stops the run when it dies,
# leaves one it did not start alone; security + shared memory refused at load. Domain id 183
# only. RESOURCE_LOCK iceoryx: RouDi is one per machine (every test that starts one, or needs
# none running, takes it).
brids_test(brids_shm_integration_tests SOURCES shm_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200 RESOURCE_LOCK iceoryx)
add_dependencies(brids_shm_integration_tests brids_launch brids_simulator brids_agent
  brids_coordinator brids_inprocess)
