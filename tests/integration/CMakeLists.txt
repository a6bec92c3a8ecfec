# The independent readers of tests/js (npm's @mcap/core, @foxglove/*, playwright-core), installed
# once per build tree: js.NpmCi runs `npm ci` from the committed lockfile into BRIDS_JS_DIR, a
# fixture (brids_js) that the mcap, recorder and web tests require; a clean clone needs nothing
# else. Without node and npm, js.NodeAndNpm fails and says so.
set(BRIDS_JS_DIR "${CMAKE_CURRENT_BINARY_DIR}/js")
foreach(f package.json package-lock.json mcap_check.mjs web_check.mjs)
  configure_file("${PROJECT_SOURCE_DIR}/tests/js/${f}" "${BRIDS_JS_DIR}/${f}" COPYONLY)
endforeach()
find_program(BRIDS_NODE node)
find_program(BRIDS_NPM npm)
if(BRIDS_NODE AND BRIDS_NPM)
  add_test(NAME js.NpmCi COMMAND "${BRIDS_NPM}" ci --no-audit --no-fund
    WORKING_DIRECTORY "${BRIDS_JS_DIR}")
  set_tests_properties(js.NpmCi PROPERTIES LABELS integration TIMEOUT 300
    FIXTURES_SETUP brids_js)
else()
  add_test(NAME js.NodeAndNpm
    COMMAND "${CMAKE_COMMAND}" -E echo "node and npm are needed (./brids deps installs them)")
  set_tests_properties(js.NodeAndNpm PROPERTIES LABELS integration WILL_FAIL TRUE)
endif()

add_subdirectory(dds)
add_subdirectory(lockstep)
add_subdirectory(bridge)
add_subdirectory(perception)
add_subdirectory(perception_clips)
add_subdirectory(recorder)
add_subdirectory(teleop)
add_subdirectory(security)
add_subdirectory(crash)
add_subdirectory(emulated_real)
add_subdirectory(mcap)
add_subdirectory(bridge_faults)
add_subdirectory(launch)
add_subdirectory(intruder)
add_subdirectory(web)
add_subdirectory(stall)
add_subdirectory(partial_sums)
add_subdirectory(shm)
