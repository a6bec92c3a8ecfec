#!/bin/sh
# The README's long-clip figures: calibrate from rendered views, render a clip under issue 5's
# conditions, track it offline and score it against the ground truth.
#   perception/scripts/long_clip.sh BUILD_BIN_DIR OUT_DIR [FRAMES] [SEED] [MARKER_MM]
# FRAMES 1000 (20 s at 50 fps), SEED 9, MARKER_MM 70 (50: ~21 px markers on 66 mm plates).
set -eu
bin=$1
out=$2
frames=${3:-1000}
seed=${4:-9}
marker=${5:-70}
mkdir -p "$out"
set -- --set perception.aruco.marker_size_mm="$marker" \
       --set perception.aruco.plate_size_mm=$((marker + 16))
if [ ! -f "$out/homography.yaml" ]; then
  "$bin/brids_render" chessboards --count 10 --out-dir "$out/boards" >/dev/null
  "$bin/brids_calibrate" intrinsics --board 9x6 --square-mm 60 --out "$out/intrinsics.yaml" \
    "$out"/boards/board_*.png
  "$bin/brids_render" arena-markers --out "$out/arena.png" >/dev/null
  "$bin/brids_calibrate" homography --intrinsics "$out/intrinsics.yaml" --image "$out/arena.png" \
    --out "$out/homography.yaml"
fi
clip="$out/clip_${marker}mm_s${seed}_${frames}.mkv"
truth="$out/truth_${marker}mm_s${seed}_${frames}.csv"
"$bin/brids_render" "$@" clip --frames "$frames" --seed "$seed" --out "$clip" --truth "$truth"
"$bin/brids_track_offline" "$@" --input "$clip" --intrinsics "$out/intrinsics.yaml" \
  --homography "$out/homography.yaml" --out "$out/poses_${marker}mm_s${seed}_${frames}.csv" \
  --truth "$truth"
