# The bridge's link against independent test equipment (tests/equipment: an e-puck1 BTcom
# emulator and a fault-injecting pty relay, Python 3 standard library): replies matched to
# their command under delays and garbage, the stop after an outage, blind travel.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
brids_script_test(equipment_selftest
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/equipment/equipment_selftest.py
  LABEL integration TIMEOUT 60)
# DDS domain 110 (110..113 and 160 are this directory's). RUN_SERIAL: real-time budgets (50 Hz cycles
# against a 100 ms reply timeout; >= 35 cycles/s under garbage; blind travel 54-57 mm of 60).
brids_test(brids_bridge_faults_tests
  SOURCES bridge_faults_test.cpp
  DEPS brids_bridge_link brids_dds LABEL integration TIMEOUT 120 RUN_SERIAL)
add_dependencies(brids_bridge_faults_tests brids_bridge)
# The bridge's safety checks (frozen poses, geofence, a killed pose stream) of the brids_bridge
# process against the same equipment, the wheels judged by epuck_btcom.py's own state; the
# test is the pose source. DDS domain 160 (161, 162: tests/integration/launch and intruder).
# RUN_SERIAL: stop-time budgets are real-time ones, and every test uses domain 160.
brids_test(brids_bridge_safety_btcom_tests
  SOURCES bridge_safety_btcom_test.cpp
  DEPS brids_dds LABEL integration TIMEOUT 120 RUN_SERIAL)
add_dependencies(brids_bridge_safety_btcom_tests brids_bridge)
