# MCAP against the official readers and writer: brids_mcap files read by npm @mcap/core and
# decoded by Foxglove's OMG IDL packages, a killed writer's file, a file of the official
# writer read by brids_mcap (tests/js/mcap_check.mjs). DDS domain 140 (loopback).
# The npm packages come from tests/js/package-lock.json: the first test runs `npm ci` into
# the build tree (a fixture the others require), so a clean clone needs nothing else.
brids_executable(brids_mcap_interop SOURCES mcap_interop_main.cpp DEPS brids_mcap brids_dds)

set(js_dir "${CMAKE_CURRENT_BINARY_DIR}/js")
foreach(f package.json package-lock.json mcap_check.mjs)
  configure_file("${PROJECT_SOURCE_DIR}/tests/js/${f}" "${js_dir}/${f}" COPYONLY)
endforeach()

find_program(BRIDS_NODE node)
find_program(BRIDS_NPM npm)
if(NOT BRIDS_NODE OR NOT BRIDS_NPM)
  add_test(NAME mcap.js.NodeAndNpm
    COMMAND "${CMAKE_COMMAND}" -E echo "node and npm are needed (./brids deps installs them)")
  set_tests_properties(mcap.js.NodeAndNpm PROPERTIES LABELS integration WILL_FAIL TRUE)
  return()
endif()

add_test(NAME mcap.js.NpmCi COMMAND "${BRIDS_NPM}" ci --no-audit --no-fund
  WORKING_DIRECTORY "${js_dir}")
set_tests_properties(mcap.js.NpmCi PROPERTIES LABELS integration TIMEOUT 300
  FIXTURES_SETUP brids_mcap_js)

foreach(check brids-file torn js-file)
  string(REPLACE "-" "_" tag "${check}")
  set(test_name "mcap.js.${tag}")
  add_test(NAME ${test_name}
    COMMAND "${BRIDS_NODE}" "${js_dir}/mcap_check.mjs" ${check} $<TARGET_FILE:brids_mcap_interop>
            "${CMAKE_CURRENT_BINARY_DIR}/scratch/${tag}"
    WORKING_DIRECTORY "${js_dir}")
  set_tests_properties(${test_name} PROPERTIES LABELS integration TIMEOUT 120
    FIXTURES_REQUIRED brids_mcap_js RESOURCE_LOCK brids_domain_140)
endforeach()
set_tests_properties(mcap.js.brids_file mcap.js.torn mcap.js.js_file PROPERTIES
  DEPENDS mcap.js.NpmCi)
