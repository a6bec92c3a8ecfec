# deploy/experiment/: statistics for multi-seed studies (and, later, the experiment command).
brids_library(brids_statistics SOURCES statistics.cpp)
brids_test(brids_statistics_unit_tests SOURCES statistics_test.cpp DEPS brids_statistics LABEL unit)
