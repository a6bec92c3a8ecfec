#!/usr/bin/env bash
# A short run of the main job: the distributed simulated experiment over DDS on loopback
# (simulator + 3 agents + coordinator as separate processes), 2 episodes, in its own domain.
# Checks the launcher's exit status, the printed table and the CSV the coordinator wrote.
# usage: main_job_test.sh <bin dir> <config> <out dir> <domain id>
set -euo pipefail
bin="$1" config="$2" out="$3" domain="$4"
rm -rf "$out"
log="$out.log"
mkdir -p "$(dirname "$log")"
timeout 240 "$bin/brids_launch" --config "$config" --set episode.episodes=2 \
  --set runtime.domain_id="$domain" --set run.out_dir="$out" >"$log" 2>&1 || {
  echo "brids_launch failed with status $?"; tail -40 "$log"; exit 1; }
grep -q "BRIDS distributed run" "$log" || { echo "no result table printed"; tail -40 "$log"; exit 1; }
csv="$out/episodes.csv"
[ -f "$csv" ] || { echo "missing $csv"; exit 1; }
rows=$(grep -vc '^#' "$csv")
# header + 2 episodes x 3 agents
[ "$rows" -eq 7 ] || { echo "expected 7 CSV lines, got $rows"; cat "$csv"; exit 1; }
grep -q '^# config=' "$csv" && grep -q '^# seed=1' "$csv" || { echo "CSV lacks provenance"; exit 1; }
png="$out/episodes.png"
"$bin/brids_plot" episodes "$csv" "$png" >/dev/null || { echo "brids_plot failed"; exit 1; }
[ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || { echo "$png is not a PNG"; exit 1; }
# The greedy evaluation ./brids run prints after the table: the final merged policies the
# distributed agents left, played in-process on the last episode's seed, equal the in-process
# run's own greedy evaluation after its last episode (distributed = in-process, lockstep).
elog="$out.eval.log"
"$bin/brids_inprocess" --config "$config" --set episode.episodes=2 --evaluate "$out" >"$elog" 2>&1 || {
  echo "brids_inprocess --evaluate failed with status $?"; cat "$elog"; exit 1; }
dist_row=$(grep -E '^ +2 +(>?[0-9]+) +[0-9.]+$' "$elog") || { echo "no evaluation row"; cat "$elog"; exit 1; }
inproc_row=$("$bin/brids_inprocess" --config "$config" --set episode.episodes=2 \
  --set learning.evaluation.greedy_after_episode=true | sed -n '/^greedy evaluation/,$p' |
  grep -E '^ +2 +(>?[0-9]+) +[0-9.]+$') || { echo "no in-process evaluation row"; exit 1; }
[ "$dist_row" = "$inproc_row" ] || {
  echo "greedy evaluation differs: distributed policies '$dist_row', in-process '$inproc_row'"; exit 1; }
# The same deployment for scripts: the coordinator started by hand with --json prints one JSON
# object instead of the table (the simulator and agents from the launcher, --only).
jlog="$out.json.log"
sets=(--set episode.episodes=1 --set episode.iterations=50 --set runtime.domain_id="$domain")
timeout 240 "$bin/brids_launch" --config "$config" "${sets[@]}" --only simulator,agent \
  >"$jlog.nodes" 2>&1 &
nodes=$!
timeout 240 "$bin/brids_coordinator" --config "$config" "${sets[@]}" --out "$out/json" --json \
  >"$jlog" 2>"$jlog.err" || { echo "brids_coordinator --json failed with status $?";
  tail -20 "$jlog.err"; kill "$nodes" 2>/dev/null; exit 1; }
kill "$nodes" 2>/dev/null || true; wait "$nodes" || true
grep -q '^{"config":.*"episodes":\[{"episode":1,' "$jlog" || { echo "no JSON summary"; cat "$jlog"; exit 1; }
[ "$(wc -l <"$jlog")" -eq 1 ] || { echo "stdout is more than the JSON line"; cat "$jlog"; exit 1; }
echo "main job short run: ok ($(grep -c '\[agent:' "$log") agent log lines)"
