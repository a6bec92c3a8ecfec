# idl/dds/: the typed C++ layer over the Cyclone DDS C API and the node runtime.
brids_library(brids_dds
  SOURCES wire_traits.cpp qos_profiles.cpp entities.cpp cyclone_xml.cpp node_runtime.cpp
  DEPS brids_wire CycloneDDS::ddsc brids_config spdlog::spdlog CLI11::CLI11 Threads::Threads)

