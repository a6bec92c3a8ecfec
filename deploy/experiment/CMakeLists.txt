# deploy/experiment/: statistics for multi-seed studies and the study command (issue 4).
brids_library(brids_statistics SOURCES statistics.cpp)
brids_test(brids_statistics_unit_tests SOURCES statistics_test.cpp DEPS brids_statistics LABEL unit)

brids_library(brids_experiment SOURCES study.cpp study_report.cpp sweep.cpp tune.cpp
  DEPS brids_statistics brids_episode_runner brids_world brids_learning brids_config brids_core)

brids_executable(brids_study SOURCES study_main.cpp
  DEPS brids_experiment brids_plots CLI11::CLI11)
brids_test(brids_study_unit_tests SOURCES study_test.cpp tune_test.cpp
  DEPS brids_experiment brids_plots LABEL unit TIMEOUT 120)

# Training throughput (not a test): the thesis experiment, compiled vs fuzzylite reward engine.
brids_executable(brids_training_bench SOURCES training_bench.cpp
  DEPS brids_experiment CLI11::CLI11)
