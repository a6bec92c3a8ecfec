# Recording (MCAP), replay, export and the viewer on a replay over real processes
# (brids_launch, the nodes), loopback-only, domain ids 80..89, 163 and 180..189. Two cases
# run the official MCAP reader by Node (tests/js/mcap_check.mjs, installed by js.NpmCi).
brids_test(brids_recorder_integration_tests SOURCES recorder_test.cpp
  DEPS brids_lockstep_support brids_session brids_perception_viewer LABEL integration
  TIMEOUT 300
  # The Recording cases share one recorded session (domains 80, 180, 181) and its directory.
  RESOURCE_LOCK brids_domain_80)
target_compile_definitions(brids_recorder_integration_tests PRIVATE
  BRIDS_NODE="$<$<BOOL:${BRIDS_NODE}>:${BRIDS_NODE}>"
  BRIDS_JS_DIR="${BRIDS_JS_DIR}")
add_dependencies(brids_recorder_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_recorder brids_replay
  brids_export brids_log_convert brids_plot brids_viewer brids_dds_probe)
# The cases that run Node need the npm packages: the brids_js fixture (tests/integration/CMakeLists.txt). The
# cases are discovered when ctest runs (gtest_discover_tests PRE_TEST); this file, read after
# the discovery's, gives those two the fixture.
set(fixture_file "${CMAKE_CURRENT_BINARY_DIR}/recorder_js_fixture.cmake")
file(WRITE "${fixture_file}"
  "foreach(t Recording.OfficialReaderAndDecoderSeeWhatTheObserverSaw "
  "RecorderKilled.FileOpensUpToItsLastWholeChunk)\n"
  "  set_tests_properties(\${t} PROPERTIES FIXTURES_REQUIRED brids_js)\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${fixture_file}")
