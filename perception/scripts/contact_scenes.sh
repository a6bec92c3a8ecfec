#!/bin/sh
# Issue 16's three scenes over FRAMES frames (the README's 20 s figures), through the same test
# as the short clips in ctest (Issue16/ContactScene.*, perception/tracker/offline_clip_test.cpp):
# 8 chessboard views under the scene's optics with one bad view, four floor-level corner markers,
# both through brids_calibrate; a clip with robots parked in contact and one touching the beetle
# tracked by brids_track_offline with default settings, scored against the ground truth.
#   perception/scripts/contact_scenes.sh BUILD_DIR [SCENE] [FRAMES] [TRACKER]
# SCENE a: 70 mm markers, k1 -0.05, 30 % vignetting, blur 1 px, noise 4 (the defaults)
#       b: 50 mm markers, 3 px horizontal motion blur, noise 6
#       c: 70 mm markers, k1 -0.15, 45 % vignetting
#       all (the default): the three
# FRAMES 1000 (20 s at 50 fps); TRACKER another brids_track_offline binary (e.g. an old
# commit's build) in place of BUILD_DIR's. The files stay in BUILD_DIR/test_tmp/.
set -eu
build=$1
scene=${2:-all}
frames=${3:-1000}
case $scene in
  a|b|c) filter="Issue16/ContactScene.*/${scene}_*" ;;
  all) filter="Issue16/ContactScene.*" ;;
  *) echo "contact_scenes.sh: scene must be a, b, c or all, not '$scene'" >&2; exit 2 ;;
esac
BRIDS_TEST_CONTACT_FRAMES=$frames BRIDS_TEST_TRACK_OFFLINE=${4:-} \
  "$build/bin/brids_perception_offline_tests" --gtest_filter="$filter"
