# MCAP against the official readers and writer: brids_mcap files read by npm @mcap/core and
# decoded by Foxglove's OMG IDL packages, a killed writer's file, a file of the official
# writer read by brids_mcap (tests/js/mcap_check.mjs). DDS domain 140 (loopback).
# The npm packages: the brids_js fixture of tests/integration/CMakeLists.txt.
brids_executable(brids_mcap_interop SOURCES mcap_interop_main.cpp DEPS brids_mcap brids_dds)

set(js_dir "${BRIDS_JS_DIR}")  # tests/integration/CMakeLists.txt: npm ci once (js.NpmCi)
if(NOT BRIDS_NODE OR NOT BRIDS_NPM)
  return()  # js.NodeAndNpm fails and says so
endif()

foreach(check brids-file torn js-file)
  string(REPLACE "-" "_" tag "${check}")
  set(test_name "mcap.js.${tag}")
  add_test(NAME ${test_name}
    COMMAND "${BRIDS_NODE}" "${js_dir}/mcap_check.mjs" ${check} $<TARGET_FILE:brids_mcap_interop>
            "${CMAKE_CURRENT_BINARY_DIR}/scratch/${tag}"
    WORKING_DIRECTORY "${js_dir}")
  set_tests_properties(${test_name} PROPERTIES LABELS integration TIMEOUT 120
    FIXTURES_REQUIRED brids_js RESOURCE_LOCK brids_domain_140)
endforeach()
