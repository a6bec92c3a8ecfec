# perception/: camera model, renderer of synthetic frames, tracker (libraries, no DDS), and
# their command-line tools. See perception/README.md.

brids_library(brids_perception_aruco SOURCES aruco_compat.cpp DEPS ${OpenCV_LIBS})

brids_library(brids_perception_camera
  SOURCES camera/camera_model.cpp camera/calibration.cpp
  DEPS brids_core brids_perception_aruco ${OpenCV_LIBS})

brids_library(brids_perception_render
  SOURCES render/renderer.cpp render/scripted_motion.cpp
  DEPS brids_perception_camera brids_perception_aruco brids_config_proto brids_core)
# The renderer's per-sample loops are test-data generation; unoptimised (Debug/asan) they
# make the unit tests several times slower, so they are always optimised.
target_compile_options(brids_perception_render PRIVATE -O2)

brids_library(brids_perception_tracker
  SOURCES tracker/tracker.cpp tracker/tracked_pose.cpp tracker/frame_source.cpp tracker/pose_score.cpp
          tracker/annotate.cpp tracker/bad_frames.cpp tracker/marker_align.cpp
  DEPS brids_perception_camera brids_perception_aruco brids_config_proto brids_core)

brids_executable(brids_calibrate SOURCES camera/calibrate_main.cpp
  DEPS brids_perception_camera brids_config CLI11::CLI11)
brids_executable(brids_render SOURCES render/render_main.cpp
  DEPS brids_perception_render brids_perception_tracker brids_config CLI11::CLI11)
brids_executable(brids_track_offline SOURCES tracker/track_offline_main.cpp
  DEPS brids_perception_tracker brids_config CLI11::CLI11)
brids_executable(brids_perception_bench SOURCES tracker/tracker_bench.cpp
  DEPS brids_perception_tracker brids_perception_render brids_config CLI11::CLI11)

brids_test(brids_perception_unit_tests
  SOURCES camera/camera_model_test.cpp camera/calibration_test.cpp render/renderer_test.cpp
          tracker/tracked_pose_test.cpp tracker/tracker_test.cpp tracker/marker_align_test.cpp
  DEPS brids_perception_tracker brids_perception_render brids_config LABEL unit)

# End to end through the tools (several processes): render, calibrate, track, compare.
brids_test(brids_perception_offline_tests
  SOURCES tracker/offline_clip_test.cpp
  DEPS brids_perception_tracker LABEL integration TIMEOUT 300)
add_dependencies(brids_perception_offline_tests brids_render brids_calibrate brids_track_offline)

# brids_calibrate through the tools: a bad chessboard view, floor reference markers with robots at
# 50 mm, a reference marker given wrong, bad heights, the dictionary.
brids_test(brids_calibrate_tool_tests
  SOURCES camera/calibrate_tool_test.cpp
  DEPS brids_perception_tracker brids_perception_render brids_config LABEL integration TIMEOUT 300)
add_dependencies(brids_calibrate_tool_tests brids_render brids_calibrate brids_track_offline)
add_subdirectory(node)
