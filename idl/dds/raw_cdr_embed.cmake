# Build step of brids_dds (see CMakeLists.txt): writes OUTPUT, a C++ file defining
# brids::dds::WireIdlText() as the bytes of INPUT (idl/wire/brids.idl), so MCAP schemas carry
# the IDL the wire types were generated from. cmake -DINPUT=.. -DOUTPUT=.. -P raw_cdr_embed.cmake
file(READ "${INPUT}" hex HEX)
string(REGEX REPLACE "(..)" "0x\\1," bytes "${hex}")
file(WRITE "${OUTPUT}.tmp"
  "// Generated at build time from idl/wire/brids.idl by idl/dds/raw_cdr_embed.cmake.\n"
  "#include <string_view>\n\n#include \"idl/dds/raw_cdr.hpp\"\n\n"
  "namespace brids::dds {\nnamespace {\n"
  "constexpr unsigned char kWireIdl[] = {${bytes}};\n}  // namespace\n"
  "std::string_view WireIdlText() {\n"
  "  return {reinterpret_cast<const char*>(kWireIdl), sizeof(kWireIdl)};\n}\n"
  "}  // namespace brids::dds\n")
configure_file("${OUTPUT}.tmp" "${OUTPUT}" COPYONLY)
