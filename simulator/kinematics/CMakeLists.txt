# simulator/kinematics/: e-puck differential drive, go-to-point control, odometry.
brids_library(brids_kinematics
  SOURCES diff_drive.cpp odometry.cpp
  DEPS brids_config brids_core)

brids_test(brids_kinematics_unit_tests
  SOURCES diff_drive_test.cpp odometry_test.cpp
  DEPS brids_kinematics LABEL unit)
