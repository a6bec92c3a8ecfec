#!/usr/bin/env bash
# Regenerates the README's figures from a real distributed run: the main job (simulator,
# 3 agents and the coordinator as separate DDS processes on loopback) with brids_recorder
# recording every topic and a headless brids_viewer drawing it, then
#   viewer.png            the viewer's last view of the last episode
#   main_episodes.png     brids_plot episodes (arrival, mean distance, scores, weights)
#   main_trajectory.png   brids_plot log: the last episode's trajectories over the arena
#   main_distance.png     brids_plot log: insect-goal distance per iteration
#   main_policy.png       brids_plot log: agent 1's last merged table, best action per state
# The recording (MCAP), its CSV export and the run's output stay in WORK_DIR.
#
# usage: deploy/plots/readme_figures.sh [--short] [--bin DIR] [--out DIR] [--work DIR]
#                                       [--domain N]
#   --short     2 episodes x 100 iterations (a quick check) instead of the main job's 5 x 500
#   --bin       the BRIDS executables (default build/release/bin)
#   --out       where the figures go (default docs/figures; relative to the repository root)
#   --work      scratch directory (default out/readme_figures; emptied first; relative to the root)
#   --domain    DDS domain id (default 87)
# Exit codes: 0 figures written; 1 a step failed (its log is shown); 2 bad command line.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin="$root/build/release/bin" out=docs/figures work=out/readme_figures
domain=87 short=0
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --short) short=1 ;;
    --bin) bin="$2"; shift ;;
    --out) out="$2"; shift ;;
    --work) work="$2"; shift ;;
    --domain) domain="$2"; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "readme_figures.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
bin=$(cd "$bin" 2>/dev/null && pwd) || { echo "readme_figures.sh: --bin: no such directory" >&2; exit 2; }
for p in brids_launch brids_recorder brids_viewer brids_plot brids_export; do
  [ -x "$bin/$p" ] || { echo "readme_figures.sh: $bin/$p missing: build first (./brids build)" >&2; exit 2; }
done
# Relative paths and the commit in the figures' provenance, never this machine's paths.
cd "$root"
config=deploy/config/sim_local.pbtxt
export BRIDS_COMMIT="${BRIDS_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}"
rm -rf "$work"
mkdir -p "$work" "$out"
sets=(--set "runtime.domain_id=$domain" --set "run.out_dir=$work/out")
[ "$short" = 1 ] && sets+=(--set episode.episodes=2 --set episode.iterations=100)

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
# Waits up to 30 s for TEXT in FILE (a node's ready line).
wait_for() {
  for _ in $(seq 300); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  echo "readme_figures.sh: no '$2' in $1:" >&2; tail -20 "$1" >&2; exit 1
}
fail() { echo "readme_figures.sh: $1 failed:" >&2; tail -30 "$2" >&2; exit 1; }

"$bin/brids_recorder" --config "$config" "${sets[@]}" --output "$work/session.mcap" \
  >"$work/recorder.log" 2>&1 &
recorder=$!; pids+=("$recorder")
"$bin/brids_viewer" --config "$config" "${sets[@]}" --headless --snapshots "$work/views" \
  --max-fps 10 >"$work/viewer.log" 2>&1 &
viewer=$!; pids+=("$viewer")
wait_for "$work/recorder.log" "recorder ready"
wait_for "$work/viewer.log" "viewer ready"
echo "running the main job$([ "$short" = 1 ] && echo " (short)") with the recorder and a headless viewer ..."
"$bin/brids_launch" --config "$config" "${sets[@]}" >"$work/launch.log" 2>&1 ||
  fail "brids_launch" "$work/launch.log"
grep "\[coordinator\]" "$work/launch.log" | tail -7 || true
kill -TERM "$recorder" "$viewer"
wait "$recorder" || fail "brids_recorder" "$work/recorder.log"
wait "$viewer" || fail "brids_viewer" "$work/viewer.log"
pids=()

last_view=$(ls "$work/views" | sort | tail -1)
[ -n "$last_view" ] || fail "the viewer (no views drawn)" "$work/viewer.log"
cp "$work/views/$last_view" "$out/viewer.png"
"$bin/brids_plot" --quiet episodes "$work/out/episodes.csv" "$out/main_episodes.png" ||
  exit 1
"$bin/brids_plot" --quiet log "$work/session.mcap" "$work/figures" || exit 1
cp "$work/figures/trajectory.png" "$out/main_trajectory.png"
cp "$work/figures/distance_trace.png" "$out/main_distance.png"
cp "$work/figures/policy.png" "$out/main_policy.png"
"$bin/brids_export" --quiet "$work/session.mcap" "$work/csv" || exit 1
grep "recorded " "$work/recorder.log" | sed 's/.*\] //'
for f in viewer main_episodes main_trajectory main_distance main_policy; do
  echo "wrote $out/$f.png ($(stat -c %s "$out/$f.png") bytes)"
done
echo "recording $work/session.mcap, CSV in $work/csv"
