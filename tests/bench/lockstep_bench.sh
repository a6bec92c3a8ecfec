#!/usr/bin/env bash
# The lockstep frame rate (3, 10, 30 agents, distributed on this machine over loopback) and
# the ddsperf ping-pong round trip on the same machine and transport, in one table.
#
#   tests/bench/lockstep_bench.sh BUILD_DIR [ITERATIONS] [EPISODES]
#
# BUILD_DIR holds bin/brids_lockstep_bench and bin/brids_launch (cmake --build BUILD_DIR
# --target brids_lockstep_bench brids_launch brids_agent brids_simulator brids_coordinator).
# Domain ids 50..53. ddsperf (cyclonedds-tools) runs with a CYCLONEDDS_URI that pins
# 127.0.0.1 with no multicast, for a bounded duration, in waitset mode (the nodes wait on
# waitsets).
set -euo pipefail
build=${1:?usage: lockstep_bench.sh BUILD_DIR [ITERATIONS] [EPISODES]}
iterations=${2:-500}
episodes=${3:-3}
here=$(cd "$(dirname "$0")" && pwd)
config="$here/../../deploy/config/sim_local.pbtxt"
work=$(mktemp -d /tmp/brids_lockstep_bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

# shellcheck source=../loopback_cyclonedds.sh
source "$here/../loopback_cyclonedds.sh"

# ddsperf ping-pong: median and mean round trip (us) over the last reported second.
timeout 20 ddsperf -i 53 -D 8 pong waitset > "$work/pong.txt" 2>&1 &
pong=$!
timeout 20 ddsperf -i 53 -D 6 ping waitset > "$work/ping.txt" 2>&1 || true
wait "$pong" || true
rtt_line=$(grep ' mean ' "$work/ping.txt" | tail -1)
rtt_mean=$(sed -E 's/.* mean ([0-9.]+)us.*/\1/' <<<"$rtt_line")
rtt_median=$(sed -E 's/.* 50% ([0-9.]+)us.*/\1/' <<<"$rtt_line")
if [[ -z "$rtt_line" ]]; then
  echo "ddsperf produced no round trips; see $work/ping.txt" >&2
  exit 1
fi

printf '%-7s %10s %14s %14s %16s %16s\n' agents frames/s "period (us)" "merge (ms)" \
  "period/rtt50" "period/rttmean"
domain=50
for n in 3 10 30; do
  line=$("$build/bin/brids_lockstep_bench" --config "$config" --agents "$n" \
    --iterations "$iterations" --episodes "$episodes" --domain "$domain" --work-dir "$work")
  domain=$((domain + 1))
  rate=$(sed -E 's/.*frames_per_s=([0-9.]+).*/\1/' <<<"$line")
  period=$(sed -E 's/.*frame_period_us=([0-9.]+).*/\1/' <<<"$line")
  merge=$(sed -E 's/.*merge_ms=([0-9.]+).*/\1/' <<<"$line")
  printf '%-7s %10s %14s %14s %16.1f %16.1f\n' "$n" "$rate" "$period" "$merge" \
    "$(bc -l <<<"$period / $rtt_median")" "$(bc -l <<<"$period / $rtt_mean")"
done
echo "ddsperf ping-pong (waitset, loopback): round trip median ${rtt_median} us, mean ${rtt_mean} us"
echo "($iterations iterations x $episodes episodes per run; medians over episodes; load: $(cut -d' ' -f1-3 /proc/loadavg))"
