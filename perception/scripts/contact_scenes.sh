#!/bin/sh
# Issue 16's three scenes (1024x768, 50 fps, camera 2.5 m, 10 robots + beetle, robots 7/8 and
# 9/10 parked in contact, robot 1 touching the beetle for the middle third): calibrate from
# rendered views under the scene's optics, render a clip, track it with default settings and
# score it against the ground truth.
#   perception/scripts/contact_scenes.sh BUILD_BIN_DIR OUT_DIR SCENE [FRAMES] [SEED] [TRACKER]
# SCENE a: 70 mm markers, k1 -0.05, 30 % vignetting, blur 1 px, noise 4 (the defaults)
#       b: 50 mm markers, 3 px horizontal motion blur (8 ms at ~0.9 m/s), noise 6
#       c: 70 mm markers, k1 -0.15, 45 % vignetting
# FRAMES 1000 (20 s), SEED 9; TRACKER another brids_track_offline binary (e.g. an old build).
set -eu
bin=$1
out=$2/scene_$3
scene=$3
frames=${4:-1000}
seed=${5:-9}
track=${6:-$bin/brids_track_offline}
marker=70
case $scene in
  a) set -- ;;
  b) set -- --set perception.renderer.motion_blur_px=3 --set perception.renderer.noise_sigma=6
     marker=50 ;;
  c) set -- --set perception.renderer.k1=-0.15 --set perception.renderer.vignetting=0.45 ;;
  *) echo "contact_scenes.sh: scene must be a, b or c, not '$scene'" >&2; exit 2 ;;
esac
mkdir -p "$out"
if [ ! -f "$out/homography.yaml" ]; then
  "$bin/brids_render" "$@" --set perception.renderer.supersampling=2 chessboards --count 7 \
    --out-dir "$out/boards" >/dev/null
  "$bin/brids_calibrate" intrinsics --board 9x6 --square-mm 60 --out "$out/intrinsics.yaml" \
    "$out"/boards/board_*.png
  "$bin/brids_render" "$@" arena-markers --out "$out/arena.png" >/dev/null
  "$bin/brids_calibrate" homography --intrinsics "$out/intrinsics.yaml" --image "$out/arena.png" \
    --out "$out/homography.yaml"
fi
clip="$out/clip_s${seed}_${frames}.mkv"
truth="$out/truth_s${seed}_${frames}.csv"
# The robots' markers (the calibration's reference markers stay the lab's 70 mm ones).
set -- "$@" --set perception.aruco.marker_size_mm=$marker \
  --set perception.aruco.plate_size_mm=$((marker + 16))
[ -f "$clip" ] || "$bin/brids_render" "$@" clip --frames "$frames" --seed "$seed" \
  --parked-pairs 2 --out "$clip" --truth "$truth" >/dev/null
# The tracker runs with default settings except the marker size the lab measured.
"$track" --set perception.aruco.marker_size_mm=$marker \
  --set perception.aruco.plate_size_mm=$((marker + 16)) --input "$clip" \
  --intrinsics "$out/intrinsics.yaml" --homography "$out/homography.yaml" \
  --out "$out/poses_s${seed}_${frames}.csv" --truth "$truth"
