# Issue 16's scenes on clips the project has never seen: tests/equipment/clip_render.py (Python
# 3 + numpy + OpenCV's Python bindings, Debian's python3-opencv, a TEST_PACKAGES entry of
# ./brids) renders them sharing no code or constants with perception/; clip_scene_test.py runs
# brids_calibrate and brids_track_offline on them and scores the poses itself. No DDS.
# The interpreter: the first of CMake's Python 3 and Debian's system one (where python3-opencv
# installs cv2) that imports cv2; without one the tests skip (exit 77) saying so, and fail
# under CI=1.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(BRIDS_CLIPS_PYTHON "${Python3_EXECUTABLE}")
foreach(py "${Python3_EXECUTABLE}" /usr/bin/python3)
  execute_process(COMMAND "${py}" -c "import cv2, numpy" RESULT_VARIABLE rc
    OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0)
    set(BRIDS_CLIPS_PYTHON "${py}")
    break()
  endif()
endforeach()
set(equipment "${PROJECT_SOURCE_DIR}/tests/equipment")
add_test(NAME perception_clips.render_selftest
  COMMAND "${BRIDS_CLIPS_PYTHON}" "${equipment}/clip_render_selftest.py")
set_tests_properties(perception_clips.render_selftest PROPERTIES
  LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)
foreach(scene a b c)
  add_test(NAME perception_clips.scene_${scene}
    COMMAND "${BRIDS_CLIPS_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/clip_scene_test.py"
      --scene ${scene} --calibrate $<TARGET_FILE:brids_calibrate>
      --track $<TARGET_FILE:brids_track_offline> --work "${CMAKE_CURRENT_BINARY_DIR}/work")
  # ~25-40 s a scene on 2 idle cores (2.5 s clip); the limit leaves room for a loaded machine.
  set_tests_properties(perception_clips.scene_${scene} PROPERTIES
    LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
