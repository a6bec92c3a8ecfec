# deploy/runner/: the in-process episode runner and its command (the main job until the
# distributed runtime runs it).
brids_library(brids_episode_runner
  SOURCES episode_runner.cpp
  DEPS brids_learning brids_coordination brids_world brids_config)

brids_executable(brids_inprocess SOURCES inprocess_main.cpp
  DEPS brids_episode_runner CLI11::CLI11)

brids_test(brids_runner_unit_tests SOURCES episode_runner_test.cpp
  DEPS brids_episode_runner brids_statistics LABEL unit TIMEOUT 300)
brids_test(brids_learning_integration_tests SOURCES learning_test.cpp
  DEPS brids_episode_runner brids_statistics LABEL integration TIMEOUT 600)
brids_test(brids_shipped_config_tests SOURCES shipped_configs_test.cpp
  DEPS brids_episode_runner LABEL unit)

# The main job, short: the README's run command path with 2 episodes.
brids_script_test(main_job_short
  COMMAND brids_inprocess --config "${PROJECT_SOURCE_DIR}/deploy/config/sim_local.pbtxt"
          --out "${PROJECT_BINARY_DIR}/test-out/main_job_short" --set episode.episodes=2 --quiet
  LABEL integration TIMEOUT 300)
