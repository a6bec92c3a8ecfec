# tests/fuzz/: fuzz targets (LLVMFuzzerTestOneInput) for everything that parses outside input,
# and their corpus (corpus/<target>/, kept in the repo; the config and FIS targets also read
# deploy/config and deploy/fuzzy as seeds).
#
#  - Normal builds link each target with replay_main.cpp into brids_fuzz_<target>_replay, and
#    CTest replays the committed corpus through it (label unit, so the sanitizer build runs
#    it too).
#  - BRIDS_FUZZ=ON (a clang build, see run_fuzzers.sh) links each target with libFuzzer
#    instead, as brids_fuzz_<target>: real fuzzing, a separate command, never part of the suite.
option(BRIDS_FUZZ "build libFuzzer executables (clang; set -fsanitize=fuzzer-no-link globally)" OFF)

function(brids_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS;EXTRA_CORPUS" ${ARGN})
  if(BRIDS_FUZZ)
    brids_executable(brids_fuzz_${name} SOURCES targets/${name}.cpp DEPS ${ARG_DEPS})
    target_link_options(brids_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe brids_fuzz_${name}_replay)
    brids_executable(${exe} SOURCES targets/${name}.cpp replay_main.cpp DEPS ${ARG_DEPS})
    brids_script_test(fuzz_corpus_${name}
      COMMAND $<TARGET_FILE:${exe}> "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}" ${ARG_EXTRA_CORPUS}
      LABEL unit TIMEOUT 120)
    set_property(GLOBAL APPEND PROPERTY BRIDS_TESTS_unit ${exe})
  endif()
endfunction()

brids_fuzz_target(sercom_client DEPS brids_bridge_protocol)
brids_fuzz_target(sercom_emulator DEPS brids_epuck_emulation)
brids_fuzz_target(actuator_line DEPS brids_bridge_protocol)
# The shipped configs and fuzzy systems are seeds too (read in place, not copied).
brids_fuzz_target(config_text DEPS brids_config EXTRA_CORPUS "${PROJECT_SOURCE_DIR}/deploy/config")
brids_fuzz_target(fis_file DEPS brids_fuzzy EXTRA_CORPUS "${PROJECT_SOURCE_DIR}/deploy/fuzzy")
