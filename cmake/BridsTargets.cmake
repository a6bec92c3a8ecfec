# The one place where BRIDS targets are declared. Every target goes through
# brids_library / brids_executable / brids_test, which set warnings, sanitizers
# and include paths. Targets list their sources explicitly (no GLOB).
# (-Wnull-dereference is left out: g++ 12 reports false positives inside libstdc++ strings.)

set(BRIDS_WARNINGS
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wformat=2 -Wimplicit-fallthrough)

function(_brids_setup target)
  cmake_parse_arguments(ARG "GENERATED" "" "" ${ARGN})
  if(NOT ARG_GENERATED)
    target_compile_options(${target} PRIVATE
      $<$<COMPILE_LANGUAGE:CXX>:${BRIDS_WARNINGS}>
      $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
    if(BRIDS_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
  if(BRIDS_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# brids_library(<name> SOURCES <files...> [DEPS <public deps...>] [PRIVATE_DEPS <...>] [GENERATED])
# Headers are included by repo-relative path: #include "agents/learning/q_table.hpp".
function(brids_library name)
  cmake_parse_arguments(ARG "GENERATED;INTERFACE" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(ARG_INTERFACE)
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}")
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
    return()
  endif()
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}")
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(ARG_GENERATED)
    _brids_setup(${name} GENERATED)
  else()
    _brids_setup(${name})
  endif()
endfunction()

# brids_executable(<name> SOURCES <files...> [DEPS <...>])
function(brids_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  _brids_setup(${name})
  set_property(GLOBAL APPEND PROPERTY BRIDS_EXECUTABLES ${name})
endfunction()

# brids_test(<name> SOURCES <files...> [DEPS <...>] LABEL unit|integration [TIMEOUT s]
#            [RESOURCE_LOCK name] [RUN_SERIAL])
# GoogleTest cases become individual CTest tests carrying the label, so
# `ctest -L unit` / `ctest -L integration` select by kind. Each case runs as its own process
# and `ctest -j` runs cases in parallel: cases that share a scenario (a DDS domain, a scratch
# directory) set RESOURCE_LOCK so CTest never runs two of them at once. RUN_SERIAL: no other
# test runs beside any of its cases (many processes with real-time budgets).
function(brids_test name)
  cmake_parse_arguments(ARG "RUN_SERIAL" "LABEL;TIMEOUT;RESOURCE_LOCK" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_LABEL)
    message(FATAL_ERROR "brids_test(${name}): LABEL unit|integration is required")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  # gtest_main first: Debian's libfuzzylite.so exports a main() of its own.
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gtest ${ARG_DEPS})
  _brids_setup(${name})
  target_compile_definitions(${name} PRIVATE
    BRIDS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" BRIDS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(lock)
  if(ARG_RESOURCE_LOCK)
    set(lock RESOURCE_LOCK ${ARG_RESOURCE_LOCK})
  endif()
  if(ARG_RUN_SERIAL)
    list(APPEND lock RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} ${lock})
  set_property(GLOBAL APPEND PROPERTY BRIDS_TESTS_${ARG_LABEL} ${name})
endfunction()

# brids_script_test(<name> COMMAND <cmd...> LABEL <label> [TIMEOUT s]) for tests that
# run whole programs (the main job, launcher scenarios).
function(brids_script_test name)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "COMMAND;DEPENDS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_test(NAME ${name} COMMAND ${ARG_COMMAND})
  set_tests_properties(${name} PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT})
endfunction()

# Aggregate targets: `unit_tests` builds every unit-test binary (the sanitizer preset
# builds only this), `integration_tests` the rest.
function(brids_finalize_test_targets)
  foreach(label unit integration)
    get_property(tests GLOBAL PROPERTY BRIDS_TESTS_${label})
    add_custom_target(${label}_tests)
    if(tests)
      add_dependencies(${label}_tests ${tests})
    endif()
  endforeach()
endfunction()

# brids_proto_library(<name> PROTOS <files relative to CMAKE_CURRENT_SOURCE_DIR> [DEPS ...])
# Generates C++ into the build tree at the same repo-relative path, so a schema
# idl/config/x.proto is included as "idl/config/x.pb.h" and imports by repo-relative path.
function(brids_proto_library name)
  cmake_parse_arguments(ARG "" "" "PROTOS;DEPS" ${ARGN})
  set(srcs)
  foreach(proto ${ARG_PROTOS})
    get_filename_component(abs "${proto}" ABSOLUTE)
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${abs}")
    string(REGEX REPLACE "\\.proto$" "" stem "${rel}")
    set(out_cc "${PROJECT_BINARY_DIR}/${stem}.pb.cc")
    set(out_h "${PROJECT_BINARY_DIR}/${stem}.pb.h")
    add_custom_command(
      OUTPUT "${out_cc}" "${out_h}"
      COMMAND protobuf::protoc --cpp_out "${PROJECT_BINARY_DIR}" -I "${PROJECT_SOURCE_DIR}" "${rel}"
      DEPENDS "${abs}" protobuf::protoc
      WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
      COMMENT "protoc ${rel}" VERBATIM)
    list(APPEND srcs "${out_cc}")
  endforeach()
  brids_library(${name} GENERATED SOURCES ${srcs} DEPS protobuf::libprotobuf ${ARG_DEPS})
endfunction()
