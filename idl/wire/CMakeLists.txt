# idl/wire/: the DDS wire contract. brids.idl is the one definition of every message; at build
# time gen_wire.py turns it into
#   - idl/wire/wire_types.hpp: the C++ value types (brids::wire), enums, constants, each type's
#     IDL name and member visitor, the IDL text and its members' fingerprint;
#   - idl/wire/wire_convert.hpp: the conversions to and from the C types (idl/dds only);
#   - the IDL handed to idlc (without @default, which idlc 0.10's C generator ignores), which
#     idlc turns into the C types of ONE static library `brids_wire` ("idl/wire/brids.h").
# Nothing generated is committed.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(brids_wire_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
file(MAKE_DIRECTORY "${brids_wire_gen_dir}/idl/wire")
set(brids_wire_generated
  "${CMAKE_CURRENT_BINARY_DIR}/wire_types.hpp"
  "${CMAKE_CURRENT_BINARY_DIR}/wire_convert.hpp"
  "${brids_wire_gen_dir}/idl/wire/brids.idl")
add_custom_command(
  OUTPUT ${brids_wire_generated}
  COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/gen_wire.py"
          "${CMAKE_CURRENT_SOURCE_DIR}/brids.idl" "${CMAKE_CURRENT_BINARY_DIR}"
  COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_BINARY_DIR}/brids_c.idl"
          "${brids_wire_gen_dir}/idl/wire/brids.idl"
  DEPENDS brids.idl gen_wire.py
  COMMENT "Generating the C++ wire types from idl/wire/brids.idl"
  VERBATIM)
add_custom_target(brids_wire_types_generate DEPENDS ${brids_wire_generated})

# The default extensibility is irrelevant (every type states its own), but it is set to
# appendable so a type added without an annotation still evolves append-only.
idlc_generate(TARGET brids_wire_idl FILES "${brids_wire_gen_dir}/idl/wire/brids.idl"
  BASE_DIR "${brids_wire_gen_dir}" DEFAULT_EXTENSIBILITY appendable)

# The value types alone (no DDS): for libraries that use wire types without talking DDS.
brids_library(brids_wire_types INTERFACE)
add_dependencies(brids_wire_types brids_wire_types_generate)

# idlc_generate gives an INTERFACE target whose sources would be compiled into every
# consumer; compile them once instead (no project warning flags: generated code).
brids_library(brids_wire GENERATED SOURCES "${CMAKE_CURRENT_BINARY_DIR}/idl/wire/brids.c"
  DEPS CycloneDDS::ddsc brids_wire_types)
target_include_directories(brids_wire PUBLIC "${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(brids_wire brids_wire_idl_generate brids_wire_types_generate)

# The schema version must move with the members: idl/wire/schema_versions.txt lists the
# fingerprint of every version (wire_schema_test.cpp).
brids_test(brids_wire_unit_tests SOURCES wire_schema_test.cpp DEPS brids_wire_types LABEL unit)
add_dependencies(brids_wire_unit_tests brids_wire_types_generate)
