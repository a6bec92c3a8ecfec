#!/bin/sh
# Issue 16's three scenes on independent clips (tests/equipment/clip_render.py: no code or
# constants shared with perception/) over FRAMES frames, through the same test as ctest's
# short clips (perception_clips.scene_*): 12 chessboard views with one bad view, four floor
# markers, both through brids_calibrate; the clip tracked by brids_track_offline with default
# settings (but the robots' marker and plate sizes), scored by the test's own code.
#   perception/scripts/independent_clips.sh BUILD_DIR [SCENE] [FRAMES] [TRACKER]
# SCENE a, b, c or all (the default); FRAMES 1000 (20 s at 50 fps, the README's figures);
# TRACKER another brids_track_offline binary (e.g. an old commit's build) in place of BUILD_DIR's.
# PYTHON=... picks the interpreter (default: python3 if it imports cv2, else Debian's).
# The files stay in BUILD_DIR/test_tmp/independent_clips/; exit 1 if a scene misses a target.
set -eu
build=$1
scene=${2:-all}
frames=${3:-1000}
tracker=${4:-$build/bin/brids_track_offline}
root=$(cd "$(dirname "$0")/../.." && pwd)
case $scene in
  a|b|c) scenes=$scene ;;
  all) scenes="a b c" ;;
  *) echo "independent_clips.sh: scene must be a, b, c or all, not '$scene'" >&2; exit 2 ;;
esac
if [ -z "${PYTHON:-}" ]; then
  PYTHON=python3
  python3 -c 'import cv2' 2>/dev/null || PYTHON=/usr/bin/python3
fi
status=0
for s in $scenes; do
  log="$build/test_tmp/independent_clips/$s.log"
  mkdir -p "$build/test_tmp/independent_clips"
  if "$PYTHON" "$root/tests/integration/perception_clips/clip_scene_test.py" --scene "$s" \
      --frames "$frames" --calibrate "$build/bin/brids_calibrate" \
      --track "$tracker" --work "$build/test_tmp/independent_clips" \
      >"$log" 2>&1; then
    :
  else
    status=1
  fi
  grep -E "^(scene $s:|FAILED|speed:|dropped)" "$log" || true
done
exit $status
