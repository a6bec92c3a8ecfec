# idl/dds/: the typed C++ layer over the Cyclone DDS C API and the node runtime.
