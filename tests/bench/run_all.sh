#!/usr/bin/env bash
# Runs every BRIDS benchmark and prints ONE table: figure | project | baseline | ratio | goal |
# met?. Each benchmark compares against a baseline measured in the same process or script
# (the machines are shared and noisy: medians and ratios). Not part of the test suite.
#
#   tests/bench/run_all.sh [BIN_DIR]      (default: build/release/bin, or $BRIDS_BENCH_BIN)
#
# Environment: BRIDS_BENCH_QUICK=1 shortens every run (a smoke test of the driver, not figures);
# BRIDS_BENCH_OUT=DIR keeps the raw outputs there (default: a temporary directory).
# DDS: domain ids 40..59 only, with a CYCLONEDDS_URI pinning 127.0.0.1 without multicast (the
# nodes generate the same loopback configuration from deploy/config/sim_local.pbtxt).
# Every step is bounded by `timeout`; the whole run takes ~6-10 min on 2 busy cores.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${1:-${BRIDS_BENCH_BIN:-$root/build/release/bin}}
bin=$(cd "$bin" && pwd) || { echo "run_all.sh: no bin dir $bin" >&2; exit 2; }
quick=${BRIDS_BENCH_QUICK:-0}
if [[ -n "${BRIDS_BENCH_OUT:-}" ]]; then
  out=$BRIDS_BENCH_OUT
  mkdir -p "$out"
else
  out=$(mktemp -d /tmp/brids_bench.XXXXXX)
  trap 'rm -rf "$out"' EXIT
fi
cd "$root"

# shellcheck source=../loopback_cyclonedds.sh
source "$root/tests/loopback_cyclonedds.sh"

log() { printf '[bench] %s\n' "$*" >&2; }
# field KEY LINE: the value of KEY=value in LINE (empty if absent).
field() { sed -nE "s/.*[ ^]$1=([^ ]+).*/\1/p" <<<" $2" | head -1; }
calc() { awk "BEGIN { printf \"%.${2:-2}f\", $1 }" 2>/dev/null; }
rows=()
row() { rows+=("$(printf '| %s | %s | %s | %s | %s | %s |' "$@")"); }
yesno() { awk "BEGIN { print ($1) ? \"yes\" : \"no\" }"; }

start=$(date +%s)
if [[ $quick == 1 ]]; then
  seeds=5 fl_seeds=2 repeats=1 iters=50 eps=2 fuzzy_min=0.05 ping_s=2 frames=5
else
  seeds=100 fl_seeds=100 repeats=3 iters=500 eps=3 fuzzy_min=0.3 ping_s=6 frames=50
fi

# 1. ddsperf ping-pong round trip (waitset mode, as the nodes wait), domain 59.
log "ddsperf ping-pong (${ping_s} s)"
timeout 30 ddsperf -i 59 -D $((ping_s + 3)) pong waitset >"$out/pong.txt" 2>&1 &
pong=$!
timeout 30 ddsperf -i 59 -D "$ping_s" ping waitset >"$out/ping.txt" 2>&1
wait "$pong" 2>/dev/null
rtt_line=$(grep ' mean ' "$out/ping.txt" | tail -1)
rtt=$(sed -nE 's/.* 50% ([0-9.]+)us.*/\1/p' <<<"$rtt_line")
rtt=${rtt:-nan}
rtt_mean=$(sed -nE 's/.* mean ([0-9.]+)us.*/\1/p' <<<"$rtt_line")

# 2. Fuzzy inference: compiled vs fuzzylite@100, accuracy vs fuzzylite@10000 on 1e5 inputs.
log "fuzzy inference (brids_fuzzy_bench)"
timeout 400 "$bin/brids_fuzzy_bench" --fis_dir=deploy/fuzzy --benchmark_min_time="$fuzzy_min" \
  >"$out/fuzzy.txt" 2>&1
while read -r line; do
  sys=$(field system "$line")
  c=$(field compiled_ns "$line") f=$(field fuzzylite100_ns "$line")
  sp=$(field speedup "$line") d=$(field maxdiff10000 "$line")
  row "fuzzy inference, $sys (1 inference, CPU)" "compiled $(calc "$c" 0) ns" \
    "fuzzylite @ res. 100: $(calc "$f" 0) ns" "$(calc "$sp" 0)x" ">= 100x" "$(yesno "$sp >= 100")"
  row "fuzzy accuracy, $sys ($(field inputs "$line") random inputs)" "max abs diff $d" \
    "fuzzylite @ res. 10000" "-" "<= 1e-3" "$(yesno "$d <= 0.001")"
done < <(grep '^BENCH fuzzy' "$out/fuzzy.txt")

# 3. Training throughput: the thesis experiment over N seeds, one thread.
log "training throughput (brids_training_bench, $seeds seeds)"
timeout 300 "$bin/brids_training_bench" --config deploy/config/study_thesis.pbtxt \
  --seeds "$seeds" --baseline-seeds "$fl_seeds" --repeats "$repeats" >"$out/training.txt" 2>&1
line=$(grep '^BENCH training' "$out/training.txt" | tail -1)
if [[ -n $line ]]; then
  c=$(field compiled_s "$line") f=$(field fuzzylite_s "$line")
  row "training: 3 strategies x 5 ep. x 500 it. x 3 agents, $seeds seeds, 1 core (CPU)" \
    "$(calc "$c" 2) s, $(calc "$(field steps_per_s "$line")/1e6" 2) M agent-steps/s" \
    "fuzzylite reward engine: $(calc "$f" 2) s, $(calc "$(field fuzzylite_steps_per_s "$line")/1e6" 2) M/s" \
    "$(calc "$f/$c" 1)x" "< 1 s (100 seeds)" "$(yesno "$c * 100 / $seeds < 1")"
fi

# 4. Episode merge, the library alone.
log "episode merge (brids_merge_bench)"
timeout 120 "$bin/brids_merge_bench" >"$out/merge.txt" 2>&1
while read -r line; do
  n=$(field agents "$line") st=$(field states "$line") m=$(field merge_us "$line")
  mode=$(field malloc "$line")
  goal="-" met="-"
  if [[ $n == 30 && $st == 640 ]]; then goal="<= 5 ms (30 agents, 640x9)"; met=$(yesno "$m <= 5000"); fi
  row "merge library, score_weighted, $n agents, ${st}x9, malloc $mode (CPU)" "$(calc "$m" 0) us" \
    "copying the $n tables: $(calc "$(field copy_us "$line")" 0) us" "$(calc "$(field ratio "$line")" 1)x" \
    "$goal" "$met"
done < <(grep -E '^BENCH merge .*strategy=score_weighted' "$out/merge.txt")

# 5. Lockstep over DDS: simulator + N agents + coordinator, frame rate, merge time, memory, in
# the main job's layout (sim_local.pbtxt's launch list: one learner a process). The goals of
# issue 19 are judged in 5a, on the layout its levers give (learners several a process,
# listener delivery); these rows are the layout most runs use, for comparison.
domain=40
for n in 3 10 30; do
  it=$iters ep=$eps
  # Bounded: 30 agents are slow, so shorter episodes; 6 of them, so the merge median is over 5
  # merges (with 2 it was the first merge alone, which pays for warm-up: 42 ms against 4-7 ms).
  if [[ $n == 30 && $quick != 1 ]]; then it=100 ep=6; fi
  log "lockstep, $n agents ($it iterations x $ep episodes, domain $domain)"
  line=$(timeout 420 "$bin/brids_lockstep_bench" --config deploy/config/sim_local.pbtxt \
    --agents "$n" --iterations "$it" --episodes "$ep" --domain "$domain" \
    --work-dir "$out/lockstep" 2>>"$out/lockstep_err.txt" | tail -1)
  echo "$line" >>"$out/lockstep.txt"
  domain=$((domain + 1))
  period=$(field frame_period_us "$line")
  [[ -z $period ]] && { row "lockstep frame period, $n agents" "failed" "-" "-" "-" "-"; continue; }
  row "lockstep frame period, sim + $n agents (one a process) + coordinator (loopback)" \
    "$(calc "$period/1000" 2) ms ($(field frames_per_s "$line") frames/s; $(field wakeups_per_frame "$line") wake-ups, $(calc "$(field cpu_us_per_frame "$line")/1000" 2) ms CPU per frame)" \
    "ddsperf ping-pong round trip $rtt us" "$(calc "$period/$rtt" 0)x" "-" "-"
  fmed=$(field frame_median_us "$line")
  [[ -n $fmed ]] && row "lockstep frame, median of 10 ms windows, $n agents (one a process)" \
    "$(calc "$fmed/1000" 2) ms" "ddsperf round trip: median $rtt us, mean $rtt_mean us" \
    "$(calc "$fmed/$rtt" 0)x median/median" "-" "-"
  merge_ms=$(field merge_ms "$line")
  row "episode merge end to end, $n agents (one a process), 640x9 (last stats -> last merged table)" \
    "$merge_ms ms" "-" "-" "-" "-"
  agent_kib=$(field rss_agent_kib "$line")
  if [[ -n $agent_kib ]]; then
    others=""
    for k in simulator coordinator launch; do
      v=$(field "rss_${k}_kib" "$line")
      [[ -n $v ]] && others+="$k $(calc "$v/1024" 1) MiB, "
    done
    row "peak resident memory, $n agents (VmHWM)" "agent $(calc "$agent_kib/1024" 1) MiB" \
      "${others%, }" "-" "agent < 30 MiB" "$(yesno "$agent_kib < 30720")"
  fi
done

# 5a. The frame at the limit (issue 19 item 1, tests/bench/README.md "2026-12-24"): the same
# lockstep run with the learners hosted several per process (brids_agent --agent-ids) and
# runtime.delivery LISTENER (the agents decide, the simulator steps, in Cyclone's
# on_data_available on the receive thread), against the same ddsperf round trip; domains 45, 46.
# BRIDS_BENCH_LIMIT_LAYOUTS overrides the layouts ("agents per-process delivery", ';'-separated).
# "3 0 waitset" is the layout and delivery of before (per-process 0: the config's launch list, one
# learner a process; WAITSET), for comparison.
limit_layouts=${BRIDS_BENCH_LIMIT_LAYOUTS:-"3 0 waitset;3 3 listener;30 15 listener"}
limit_domain=45
IFS=';' read -ra limit_list <<<"$limit_layouts"
# The 3-agent rows run 3 episodes of 3000 frames: the first ~1000 frames after the start are
# 1.5-3x slower than the rest (the frame interval by 50-frame bucket: 110-175 us in the first
# 0.2 s, 58-63 us after; not the learning, whose in-process run costs 3-13 us a frame, but the
# processes' start), and ddsperf's round trip is taken over 6 s; 500-frame episodes would
# measure mostly the start (tests/bench/README.md "2026-12-24: the frame's readers in order").
for layout in "${limit_list[@]}"; do
  read -r n per del <<<"$layout"
  it=$iters ep=$eps
  if [[ $n -ge 30 && $quick != 1 ]]; then it=100 ep=6; fi
  if [[ $n -lt 30 && $quick != 1 ]]; then it=3000 ep=3; fi
  procs=$n
  [[ $per -gt 0 ]] && procs=$(( (n + per - 1) / per ))
  log "lockstep at the limit, $n agents in $procs process(es), $del delivery ($it x $ep, domain $limit_domain)"
  line=$(timeout 420 "$bin/brids_lockstep_bench" --config deploy/config/sim_local.pbtxt \
    --agents "$n" --iterations "$it" --episodes "$ep" --domain "$limit_domain" \
    --agents-per-process "$per" --delivery "$del" \
    --work-dir "$out/lockstep_limit" 2>>"$out/lockstep_limit_err.txt" | tail -1)
  echo "$line" >>"$out/lockstep_limit.txt"
  limit_domain=$((limit_domain + 1))
  label="sim + $n agents in $procs agent process(es), $del delivery, + coordinator (loopback)"
  period=$(field frame_period_us "$line")
  [[ -z $period ]] && { row "lockstep frame period, $label" "failed" "-" "-" "-" "-"; continue; }
  factor=-
  [[ $n == 3 ]] && factor=2
  [[ $n == 30 ]] && factor=20
  goal="-" met="-"
  if [[ $factor != - ]]; then goal="<= ${factor}x round trip"; met=$(yesno "$period <= $factor * $rtt"); fi
  row "lockstep frame period, $label" \
    "$(calc "$period/1000" 3) ms ($(field wakeups_per_frame "$line") wake-ups, $(calc "$(field cpu_us_per_frame "$line")/1000" 2) ms CPU per frame)" \
    "ddsperf round trip: median $rtt us, mean $rtt_mean us" \
    "$(calc "$period/$rtt" 1)x median, $(calc "$period/$rtt_mean" 1)x mean" "$goal" "$met"
  merge=$(field merge_ms "$line")
  if [[ -n $merge && $per -gt 0 ]]; then
    goal="-" met="-"
    if [[ $n == 30 ]]; then goal="<= 5 ms (30 agents)"; met=$(yesno "$merge <= 5"); fi
    row "episode merge end to end, $label (last stats -> last merged table)" "$merge ms" "-" "-" "$goal" "$met"
  fi
  fmed=$(field frame_median_us "$line")
  if [[ -n $fmed ]]; then
    goal="-" met="-"
    if [[ $factor != - ]]; then goal="<= ${factor}x (median/median)"; met=$(yesno "$fmed <= $factor * $rtt"); fi
    row "lockstep frame, median of 10 ms windows, $label" "$(calc "$fmed/1000" 3) ms" \
      "ddsperf round trip: median $rtt us" "$(calc "$fmed/$rtt" 1)x median/median" "$goal" "$met"
  fi
done

# 5b. The lockstep pattern alone (brids_lockstep_proto_bench, tests/bench/README.md): today's
# (waitset, a frame's poses as N+1 samples) against the levers (delivery in Cyclone's listener
# on the receive thread; one sample per frame), sim + N agents + 2 more frame readers (the
# coordinator and the observer), the median of 3 interleaved runs each; domain 44.
if [[ -x "$bin/brids_lockstep_proto_bench" ]]; then
  for n in 3 30; do
    frames_n=3000
    [[ $n == 30 ]] && frames_n=600
    [[ $quick == 1 ]] && frames_n=200
    log "lockstep pattern alone, $n agents ($frames_n frames, 4 variants x 3)"
    for rep in 1 2 3; do
      for variant in "waitset separate" "waitset one" "listener separate" "listener one"; do
        set -- $variant
        timeout 300 "$bin/brids_lockstep_proto_bench" --agents "$n" --frames "$frames_n" --delivery "$1" \
          --poses "$2" --observers 2 --domain 44 2>>"$out/proto_err.txt" |
          grep '^BENCH lockstep_proto' >>"$out/proto_$n.txt"
      done
    done
    for variant in "waitset separate" "waitset one" "listener separate" "listener one"; do
      set -- $variant
      med() {
        grep "delivery=$1 poses=$2 " "$out/proto_$n.txt" | sed -nE "s/.* $3=([0-9.]+).*/\1/p" |
          sort -g | awk '{v[NR]=$1} END {if (NR) print v[int((NR+1)/2)]}'
      }
      p=$(med "$1" "$2" frame_period_us) w=$(med "$1" "$2" wakeups_per_frame)
      c=$(med "$1" "$2" cpu_us_per_frame)
      [[ -z $p ]] && continue
      label="today's pattern"
      [[ $variant != "waitset separate" ]] && label="lever"
      row "lockstep pattern alone ($label), $n agents + 2 frame readers: $1 delivery, poses $2" \
        "$(calc "$p/1000" 3) ms ($w wake-ups, $(calc "$c/1000" 2) ms CPU per frame)" \
        "ddsperf ping-pong round trip $rtt us" "$(calc "$p/$rtt" 1)x" "-" "-"
    done
  done
fi

# 5d. iceoryx shared memory (runtime.network.shared_memory; tests/bench/README.md "2026-12-24
# (h-shm)"): ddsperf -L ping-pong and the 3-agent frame (3 learners in 1 process, listener),
# each without and with shared memory, interleaved (tests/bench/lockstep_bench_shm.sh: it starts
# and stops RouDi itself, brids_launch its own); domains 57, 58. Skipped with the reason when
# iox-roudi is missing or a RouDi already runs.
log "shared memory vs network: ddsperf -L and the 3-agent frame ($repeats interleaved runs)"
if [[ $quick == 1 ]]; then shm_args=(1 50 2); else shm_args=("$repeats" "$iters" "$eps"); fi
"$here/lockstep_bench_shm.sh" "$bin" "$out/shm" "${shm_args[@]}" >"$out/shm.txt" 2>>"$out/shm_err.txt"
shm_med() {  # KIND SHM KEY: the median over the runs
  grep "^$1 shm=$2 " "$out/shm.txt" | sed -nE "s/.* $3=([0-9.]+).*/\1/p" | sort -g |
    awk '{v[NR]=$1} END {if (NR) print v[int((NR+1)/2)]}'
}
if skip=$(sed -nE 's/^shm_skipped reason=(.*)/\1/p' "$out/shm.txt" | tr '_' ' ') && [[ -n $skip ]]; then
  for what in "ddsperf ping-pong -L, shared memory vs network" "lockstep frame, 3 agents in 1 process, listener, shared memory vs network"; do
    row "$what" "skipped: $skip" "-" "-" "-" "-"
  done
else
  d0=$(shm_med shm_ddsperf 0 median_us) d1=$(shm_med shm_ddsperf 1 median_us)
  row "ddsperf ping-pong -L (peer's round trip; each process also answers itself), shared memory" \
    "${d1:-failed} us median" "network (same -L): ${d0:-failed} us median" \
    "$( [[ -n $d0 && -n $d1 ]] && calc "$d1/$d0" 2)x" "-" "-"
  f0=$(shm_med shm_lockstep 0 frame_period_us) f1=$(shm_med shm_lockstep 1 frame_period_us)
  m0=$(shm_med shm_lockstep 0 frame_median_us) m1=$(shm_med shm_lockstep 1 frame_median_us)
  fail1=$(grep -m1 '^shm_lockstep shm=1 .*failed=' "$out/shm.txt" | sed -nE 's/.*failed=([^ ]+).*/\1/p' | tr '_' ' ')
  row "lockstep frame, 3 agents in 1 process, listener, network (this block's runs)" \
    "${f0:-failed} us period, ${m0:-?} us median of 10 ms windows" "ddsperf -L network: ${d0:-?} us" \
    "$( [[ -n $f0 && -n $d0 ]] && calc "$f0/$d0" 1)x" "-" "-"
  row "lockstep frame, 3 agents in 1 process, listener, shared memory" \
    "${f1:-failed${fail1:+: $fail1}}${f1:+ us period, ${m1:-?} us median of 10 ms windows}" \
    "network lockstep ${f0:-?} us; ddsperf -L shared memory ${d1:-?} us" \
    "$( [[ -n $f1 && -n $f0 ]] && calc "$f1/$f0" 2)x network" "-" "-"
fi

# 5c. Across machines at scale (tests/bench/netns_bench.sh; h-scale2's block): 30 and 100
# learners (issue 19's 100; the insect is entity 0 since wire schema 8, so robot 100 is a
# robot; up to schema 7 it was the insect's id and 99 was the most that ran), one
# agent process per machine, 4 network namespaces joined by veth pairs and a bridge next to the
# same run in one namespace on loopback; domain ids 54/55 inside the namespaces. Root and
# `ip netns` only: otherwise each row says why it was skipped.
netns_skip=""
if [[ $(id -u) != 0 ]]; then
  netns_skip="skipped: not root (ip netns needs root)"
elif ! ip netns list >/dev/null 2>&1; then
  netns_skip="skipped: ip netns does not work here"
fi
for n in 30 100; do
  if [[ -n $netns_skip ]]; then
    row "across 4 namespaces vs one host, $n learners" "$netns_skip" "-" "-" "-" "-"
    continue
  fi
  nit=50 nep=3
  [[ $quick == 1 ]] && nit=10
  log "across namespaces, $n learners ($nit iterations x $nep episodes)"
  timeout 1500 "$here/netns_bench.sh" "$bin" "$n" "$nit" "$nep" >"$out/netns_$n.txt" 2>&1
  for where in 4ns 1host; do
    line=$(grep "^BENCH netns where=$where " "$out/netns_$n.txt" | tail -1)
    if [[ -z $line ]]; then
      row "across namespaces ($where), $n learners" "failed (see $out/netns_$n.txt)" "-" "-" "-" "-"
      continue
    fi
    label="4 namespaces + bridge (veth)"
    [[ $where == 1host ]] && label="one host (loopback)"
    row "$n learners, $label, $(field processes "$line") processes: matched -> frame 0, frame mean / median" \
      "$(field start_s "$line") s; $(calc "$(field frame_period_us "$line")/1000" 1) / $(calc "$(field frame_median_us "$line")/1000" 1) ms" \
      "ddsperf round trip $rtt us" "$(calc "$(field frame_period_us "$line")/$rtt" 0)x" "-" "-"
    row "$n learners, $label: merge end to end, peak RSS (agent process / coordinator / simulator), packets per frame" \
      "$(field merge_ms "$line") ms; $(calc "$(field rss_agent_kib "$line")/1024" 1) / $(calc "$(field rss_coordinator_kib "$line")/1024" 1) / $(calc "$(field rss_simulator_kib "$line")/1024" 1) MiB; $(field packets_per_frame "$line") packets" \
      "-" "-" "-" "-"
  done
done

# 6. The other subsystems' benchmarks (their own baselines), when built.
if [[ -x "$bin/brids_perception_bench" ]]; then
  log "tracker (brids_perception_bench, $frames frames)"
  timeout 300 "$bin/brids_perception_bench" --frames "$frames" >"$out/tracker.txt" 2>&1
  t=$(grep -m1 'tracker (robots' "$out/tracker.txt" | awk -F'|' '{gsub(/ /,"",$5); print $5}')
  p=$(grep -m1 'detectMarkers' "$out/tracker.txt" | awk -F'|' '{gsub(/ /,"",$5); print $5}')
  [[ -n $t && -n $p ]] && row "tracker, 1024x768, 10 robots + beetle, 70 mm markers" "$t ms/frame" \
    "full-frame detectMarkers, defaults: $p ms" "$(calc "$p/$t" 1)x" "-" "-"
fi
if [[ -x "$bin/brids_bridge_bench" ]]; then
  log "bridge (brids_bridge_bench)"
  timeout 120 "$bin/brids_bridge_bench" >"$out/bridge.txt" 2>&1
  b=$(grep -m1 'command->motor' "$out/bridge.txt")
  [[ -n $b ]] && row "bridge command -> motor, $(awk '{print $1}' <<<"$b")" \
    "$(sed -nE 's/.*command->motor median +([0-9.]+) ms.*/\1/p' <<<"$b") ms" \
    "reply round trip $(sed -nE 's/.*round trip median +([0-9.]+) ms.*/\1/p' <<<"$b") ms" "-" "-" "-"
fi

echo
echo "| figure | project | baseline | ratio | goal | met? |"
echo "|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
echo
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u '+%Y-%m-%d %H:%M UTC'); commit $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown); $(( $(date +%s) - start )) s"
[[ -n "${BRIDS_BENCH_OUT:-}" ]] && echo "raw outputs: $out"
exit 0
