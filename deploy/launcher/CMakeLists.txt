# deploy/launcher/: brids_launch — starts, supervises and stops a deployment.
brids_library(brids_launcher SOURCES launch_plan.cpp supervisor.cpp roudi.cpp child_process.cpp
  DEPS brids_config brids_agent_ids brids_dds)
brids_executable(brids_launch SOURCES main.cpp DEPS brids_launcher CLI11::CLI11)

brids_test(brids_launcher_unit_tests SOURCES launch_plan_test.cpp DEPS brids_launcher LABEL unit)
brids_test(brids_launcher_integration_tests SOURCES supervisor_test.cpp
  DEPS brids_launcher LABEL integration TIMEOUT 120)
add_dependencies(brids_launcher_integration_tests brids_launch)
