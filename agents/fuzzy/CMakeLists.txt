# agents/fuzzy/: fuzzy inference systems loaded from .fis data files (fuzzylite), and the
# compiled evaluator that gives the same answers on the hot path.
brids_library(brids_fuzzy
  SOURCES fuzzy_system.cpp fis_text.cpp compiled_fis.cpp fis_cache.cpp
  DEPS fuzzylite::fuzzylite brids_config PRIVATE_DEPS brids_core)

brids_test(brids_fuzzy_unit_tests
  SOURCES fuzzy_system_test.cpp compiled_fis_test.cpp
  DEPS brids_fuzzy brids_core LABEL unit)

# fuzzylite at resolution 100 and 10000 against the compiled evaluator on the same 1e5 inputs.
brids_executable(brids_fuzzy_bench
  SOURCES fuzzy_bench.cpp
  DEPS brids_fuzzy brids_core benchmark::benchmark)
