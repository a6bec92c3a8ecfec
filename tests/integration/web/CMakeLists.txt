# brids_web (deploy/web) against independent clients during real distributed runs on loopback
# DDS domains 164 and 165 (166 spare): the official @foxglove/ws-protocol client, and headless
# Chromium (Debian's chromium) driven by playwright-core (tests/js/web_check.mjs). The npm
# packages: the brids_js fixture of tests/integration/CMakeLists.txt (one `npm ci` per build tree). The dashboard test's
# screenshot goes to <build>/test-out/web/dashboard.png.
brids_executable(web_bus_reader SOURCES bus_reader.c DEPS brids_wire)

set(js_dir "${BRIDS_JS_DIR}")  # tests/integration/CMakeLists.txt: npm ci once (js.NpmCi)
find_program(BRIDS_CHROMIUM chromium)
if(NOT BRIDS_NODE OR NOT BRIDS_NPM OR NOT BRIDS_CHROMIUM)
  add_test(NAME web.js.NodeNpmChromium
    COMMAND "${CMAKE_COMMAND}" -E echo "node, npm and chromium are needed (./brids deps installs them)")
  set_tests_properties(web.js.NodeNpmChromium PROPERTIES LABELS integration WILL_FAIL TRUE)
  return()
endif()

set(common --bin "$<TARGET_FILE_DIR:brids_web>" --source "${PROJECT_SOURCE_DIR}")
add_test(NAME web.foxglove.PosesAndSceneEqualTheBus
  COMMAND "${BRIDS_NODE}" "${js_dir}/web_check.mjs" foxglove ${common}
          --scratch "${CMAKE_CURRENT_BINARY_DIR}/scratch/foxglove" --domain 164
  WORKING_DIRECTORY "${js_dir}")
add_test(NAME web.dashboard.RobotsMoveTableGrowsEStopLatches
  COMMAND "${BRIDS_NODE}" "${js_dir}/web_check.mjs" dashboard ${common}
          --scratch "${CMAKE_CURRENT_BINARY_DIR}/scratch/dashboard" --domain 165
          --chromium "${BRIDS_CHROMIUM}" --shots "${PROJECT_BINARY_DIR}/test-out/web"
  WORKING_DIRECTORY "${js_dir}")
set_tests_properties(web.foxglove.PosesAndSceneEqualTheBus PROPERTIES LABELS integration
  TIMEOUT 60 FIXTURES_REQUIRED brids_js RESOURCE_LOCK brids_domain_164)
set_tests_properties(web.dashboard.RobotsMoveTableGrowsEStopLatches PROPERTIES LABELS integration
  TIMEOUT 60 FIXTURES_REQUIRED brids_js RESOURCE_LOCK brids_domain_165)
# The programs the runs need are built by `all`; name them for a build of this directory only.
add_custom_target(brids_web_test_programs DEPENDS brids_web web_bus_reader brids_launch
  brids_simulator brids_agent brids_coordinator)
