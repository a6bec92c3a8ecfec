# idl/wire/: the DDS wire contract (IDL), generated at build time by idlc into ONE static
# library `brids_wire`. Include the generated C header as "idl/wire/brids.h".
# The default extensibility is irrelevant (every type states its own), but it is set to
# appendable so a type added without an annotation still evolves append-only.
set(BRIDS_WIRE_IDL brids.idl)

idlc_generate(TARGET brids_wire_idl FILES ${BRIDS_WIRE_IDL}
  BASE_DIR "${PROJECT_SOURCE_DIR}" DEFAULT_EXTENSIBILITY appendable)

# idlc_generate gives an INTERFACE target whose sources would be compiled into every
# consumer; compile them once instead (no project warning flags: generated code).
set(brids_wire_sources)
foreach(idl ${BRIDS_WIRE_IDL})
  get_filename_component(stem "${idl}" NAME_WE)
  list(APPEND brids_wire_sources "${CMAKE_CURRENT_BINARY_DIR}/idl/wire/${stem}.c")
endforeach()
brids_library(brids_wire GENERATED SOURCES ${brids_wire_sources} DEPS CycloneDDS::ddsc)
target_include_directories(brids_wire PUBLIC "${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(brids_wire brids_wire_idl_generate)
