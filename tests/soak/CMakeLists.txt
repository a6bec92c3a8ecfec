# tests/soak/: the bounded soak run (a program, not a test: ./brids soak, tests/soak/soak.sh;
# domain ids 231..239) and its short smoke test (domain 230).
brids_executable(brids_soak SOURCES soak.cpp
  DEPS brids_lockstep_support brids_procfs CLI11::CLI11 spdlog::spdlog)
brids_test(brids_soak_integration_tests SOURCES soak_smoke_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 150)
add_dependencies(brids_soak_integration_tests
  brids_soak brids_launch brids_agent brids_simulator brids_coordinator)
