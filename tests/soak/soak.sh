#!/usr/bin/env bash
# A bounded soak run (not a test): the free-running simulator, N agents and the coordinator as
# separate processes over DDS on loopback (brids_launch, runtime.mode REAL_TIME, episodes back
# to back) for M minutes, watched by brids_soak's own participant; at the end one table of
# memory growth per node kind, missed and late frames, latency percentiles, episodes and load,
# and the same as `SOAK key=value` lines (tests/soak/README.md).
#
#   tests/soak/soak.sh BIN_DIR [--minutes M | --seconds S] [--agents N] [--rate HZ]
#                      [--decision-hz HZ] [--episode-s S] [--warmup S] [--sample-s S]
#                      [--domain 230..232] [--work-dir DIR] [--set dotted.path=value ...]
#
# Defaults: 10 minutes, 30 agents (31 poses a frame), 50 Hz, decisions at the frame rate,
# 20 s episodes, 30 s warm-up, RSS every 5 s, domain 231. BIN_DIR holds brids_soak and
# brids_launch, brids_simulator, brids_agent, brids_coordinator. The run is bounded by
# `timeout` (its length + 2 min); its log and out/ stay in the work directory (printed).
set -euo pipefail
bin=${1:?usage: soak.sh BIN_DIR [--minutes M | --seconds S] [brids_soak flags...]}
shift
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=../loopback_cyclonedds.sh
source "$here/../loopback_cyclonedds.sh"

minutes=10
seconds=
work=
args=()
while (($#)); do
  case "$1" in
    --minutes) minutes=${2:?--minutes M}; shift 2 ;;
    --seconds) seconds=${2:?--seconds S}; shift 2 ;;
    --work-dir) work=${2:?--work-dir DIR}; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
seconds=${seconds:-$(awk -v m="$minutes" 'BEGIN { print m * 60 }')}
bound=$(awk -v s="$seconds" 'BEGIN { printf "%d", s + 120 }')
work=${work:-$(mktemp -d /tmp/brids_soak.XXXXXX)}
echo "[soak] ${seconds} s; log and outputs in $work (load now: $(cut -d' ' -f1-3 /proc/loadavg))" >&2
exec timeout -k 15 "$bound" "$bin/brids_soak" --config "$here/../../deploy/config/sim_realtime.pbtxt" \
  --seconds "$seconds" --work-dir "$work" "${args[@]}"
