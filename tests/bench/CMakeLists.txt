# tests/bench/: benchmarks (not tests). lockstep_bench.sh runs brids_lockstep_bench and ddsperf.
brids_executable(brids_lockstep_bench SOURCES lockstep_bench.cpp
  DEPS brids_lockstep_support brids_procfs CLI11::CLI11)
brids_executable(brids_merge_bench SOURCES merge_bench.cpp DEPS brids_coordination)
brids_executable(brids_lockstep_proto_bench SOURCES lockstep_proto.cpp DEPS brids_dds CLI11::CLI11)
