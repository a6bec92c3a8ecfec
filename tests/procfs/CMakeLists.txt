# tests/procfs/: what the benchmarks and the soak run read about the node processes from /proc.
brids_library(brids_procfs SOURCES procfs.cpp)
