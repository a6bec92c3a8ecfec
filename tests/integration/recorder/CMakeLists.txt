# Recording (MCAP), replay, export and the viewer on a replay over real processes
# (brids_launch, the nodes), loopback-only, domain ids 80..89, 163 and 180..189. Two cases
# run the official MCAP reader by Node (tests/js/mcap_check.mjs, installed by mcap.js.NpmCi).
find_program(BRIDS_NODE node)
if(NOT BRIDS_NODE)
  set(BRIDS_NODE "")
endif()
brids_test(brids_recorder_integration_tests SOURCES recorder_test.cpp
  DEPS brids_lockstep_support brids_session brids_perception_viewer LABEL integration
  TIMEOUT 300
  # The Recording cases share one recorded session (domains 80, 180, 181) and its directory.
  RESOURCE_LOCK brids_domain_80)
target_compile_definitions(brids_recorder_integration_tests PRIVATE
  BRIDS_NODE="${BRIDS_NODE}"
  BRIDS_JS_DIR="${PROJECT_BINARY_DIR}/tests/integration/mcap/js")
add_dependencies(brids_recorder_integration_tests
  brids_launch brids_agent brids_simulator brids_coordinator brids_recorder brids_replay
  brids_export brids_log_convert brids_plot brids_viewer brids_dds_probe)
# The cases that run Node need the npm packages: the fixture of tests/integration/mcap. The
# cases are discovered when ctest runs (gtest_discover_tests PRE_TEST); this file, read after
# the discovery's, gives those two the fixture.
set(fixture_file "${CMAKE_CURRENT_BINARY_DIR}/recorder_js_fixture.cmake")
file(WRITE "${fixture_file}"
  "foreach(t Recording.OfficialReaderAndDecoderSeeWhatTheObserverSaw "
  "RecorderKilled.FileOpensUpToItsLastWholeChunk)\n"
  "  set_tests_properties(\${t} PROPERTIES FIXTURES_REQUIRED brids_mcap_js)\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${fixture_file}")
