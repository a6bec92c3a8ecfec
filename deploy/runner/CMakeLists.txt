# deploy/runner/: the in-process episode runner and its command (the main job until the
# distributed runtime runs it).
brids_library(brids_episode_runner
  SOURCES episode_runner.cpp
  DEPS brids_learning brids_coordination brids_world brids_config)

brids_executable(brids_inprocess SOURCES inprocess_main.cpp
  DEPS brids_episode_runner brids_policy_file CLI11::CLI11)

brids_test(brids_runner_unit_tests SOURCES episode_runner_test.cpp
  DEPS brids_episode_runner brids_statistics LABEL unit TIMEOUT 300)
brids_test(brids_learning_integration_tests SOURCES learning_test.cpp
  DEPS brids_episode_runner brids_statistics LABEL integration TIMEOUT 600)
brids_test(brids_shipped_config_tests SOURCES shipped_configs_test.cpp
  DEPS brids_episode_runner LABEL unit)

# The main job, short: the README's run command path (distributed, over DDS) with 2 episodes.
brids_script_test(main_job_short
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/main_job_test.sh" "${PROJECT_BINARY_DIR}/bin"
          "${PROJECT_SOURCE_DIR}/deploy/config/sim_local.pbtxt"
          "${PROJECT_BINARY_DIR}/test-out/main_job_short" 141
  LABEL integration TIMEOUT 300)
# The in-process form of the main job.
brids_script_test(inprocess_job_short
  COMMAND brids_inprocess --config "${PROJECT_SOURCE_DIR}/deploy/config/sim_local.pbtxt"
          --out "${PROJECT_BINARY_DIR}/test-out/inprocess_job_short" --set episode.episodes=2 --quiet
  LABEL integration TIMEOUT 120)
# Bad input to the programs: clear one-line errors naming the place, exit status 2.
brids_script_test(bad_input_exit_codes
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.sh" "${PROJECT_BINARY_DIR}/bin"
          "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}/test-out/bad_input"
  LABEL integration TIMEOUT 120)
# Command-line manners: --help with examples and exit codes, one-line flag errors, status 2.
brids_script_test(help_examples_and_exit_codes
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/help_test.sh" "${PROJECT_BINARY_DIR}/bin"
  LABEL integration TIMEOUT 120)
