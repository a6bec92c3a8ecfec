# Recording, replay, export and the viewer on a replay over real processes (brids_launch, the
# nodes), loopback-only, domain ids 80..89 and 180..189.
brids_test(brids_recorder_integration_tests SOURCES recorder_test.cpp
  DEPS brids_lockstep_support brids_record_log brids_perception_viewer LABEL integration
  TIMEOUT 300
  # The Recording cases share one recorded session (domains 80, 180, 181) and its directory.
  RESOURCE_LOCK brids_domain_80)
add_dependencies(brids_recorder_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_recorder brids_replay
  brids_export brids_plot brids_viewer brids_dds_probe)
