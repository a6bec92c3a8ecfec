#!/usr/bin/env bash
# iceoryx shared memory (runtime.network.shared_memory, idl/dds/shared_memory.hpp) against the
# network path, interleaved: for each of REPEATS runs, ddsperf ping-pong without and with shared
# memory, then the same-host 3-agent lockstep frame (3 learners in 1 agent process, listener
# delivery; brids_lockstep_bench) without and with it. Not a test (tests/bench/README.md).
#
#   tests/bench/lockstep_bench_shm.sh BIN_DIR OUT_DIR [REPEATS=3] [ITERATIONS=500] [EPISODES=3]
#
# Prints key=value lines, one per measurement:
#   shm_ddsperf shm=0|1 rep=R median_us=.. mean_us=..   (the peer's round trip, see below)
#   shm_lockstep shm=0|1 rep=R <brids_lockstep_bench's line> | failed=<why>
#   shm_skipped reason=<why>                             (iox-roudi missing, or one already runs)
# ddsperf uses shared memory only with -L (Cyclone 0.10 refuses iceoryx to endpoints that ignore
# local ones, and ddsperf ignores them without -L), so both ddsperf variants run with -L:
# each process also answers its own pings, and the figure is the peer's line ("vm:<pong pid>").
# The topic is OU (a fixed-size sequence number), the config CYCLONEDDS_URI (loopback, plus
# <SharedMemory> for shm=1); RouDi for ddsperf is started and stopped here with a one-pool
# config; the lockstep runs' RouDi is brids_launch's own. Domains 57 (ddsperf) and 58 (lockstep).
# A lockstep run that has not completed after 150 s is reported failed (with the launcher's
# stall lines); after one failed shared-memory run the later ones are not attempted.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=$(cd "${1:?BIN_DIR}" && pwd)
out=${2:?OUT_DIR}
repeats=${3:-3} iters=${4:-500} eps=${5:-3}
mkdir -p "$out"
cd "$root"
# shellcheck source=../loopback_cyclonedds.sh
source "$root/tests/loopback_cyclonedds.sh"
loopback_uri=$CYCLONEDDS_URI

roudi_running() {
  python3 -c 'import socket,sys
s=socket.socket(socket.AF_UNIX,socket.SOCK_DGRAM)
try: s.connect("/tmp/roudi")
except OSError: sys.exit(1)'
}
if ! command -v iox-roudi >/dev/null; then
  echo "shm_skipped reason=iox-roudi_not_installed_(apt-get_install_iceoryx)"
  exit 0
fi
if roudi_running; then
  echo "shm_skipped reason=an_iceoryx_RouDi_already_runs_on_this_machine_(/tmp/roudi)"
  exit 0
fi

roudi_pid=
stop_roudi() {
  [[ -z $roudi_pid ]] && return
  kill -TERM "$roudi_pid" 2>/dev/null
  for _ in $(seq 100); do kill -0 "$roudi_pid" 2>/dev/null || break; sleep 0.05; done
  kill -KILL "$roudi_pid" 2>/dev/null
  wait "$roudi_pid" 2>/dev/null
  roudi_pid=
}
trap stop_roudi EXIT
start_roudi() {
  printf '[general]\nversion = 1\n\n[[segment]]\n\n[[segment.mempool]]\nsize = 128\ncount = 1024\n' \
    >"$out/roudi_ddsperf.toml"
  iox-roudi -c "$out/roudi_ddsperf.toml" -l warning >"$out/roudi_ddsperf.log" 2>&1 &
  roudi_pid=$!
  for _ in $(seq 200); do
    grep -q 'RouDi is ready for clients' "$out/roudi_ddsperf.log" && return 0
    kill -0 "$roudi_pid" 2>/dev/null || break
    sleep 0.05
  done
  return 1
}

ddsperf_run() {  # SHM REP
  local shm=$1 rep=$2 uri=$loopback_uri
  local tag="ddsperf_shm$1_$2"
  if [[ $shm == 1 ]]; then
    uri=${uri/<\/Domain>/<SharedMemory><Enable>true</Enable><LogLevel>warn</LogLevel></SharedMemory></Domain>}
    start_roudi || { echo "shm_ddsperf shm=1 rep=$rep failed=RouDi_not_ready"; stop_roudi; return; }
  fi
  CYCLONEDDS_URI=$uri timeout 30 ddsperf -L -TOU -i 57 -D 9 pong waitset >"$out/${tag}_pong.txt" 2>&1 &
  local pong=$!
  CYCLONEDDS_URI=$uri timeout 30 ddsperf -L -TOU -i 57 -D 6 ping waitset >"$out/${tag}_ping.txt" 2>&1
  wait "$pong" 2>/dev/null
  [[ $shm == 1 ]] && stop_roudi
  # The ping process's lines name the answering process: keep the peer's (not its own pid).
  local self line
  self=$(sed -nE '1s/^\[([0-9]+)\].*/\1/p' "$out/${tag}_ping.txt")
  line=$(grep ' mean ' "$out/${tag}_ping.txt" | grep -v "vm:$self " | tail -1)
  echo "shm_ddsperf shm=$shm rep=$rep median_us=$(sed -nE 's/.* 50% ([0-9.]+)us.*/\1/p' <<<"$line") mean_us=$(sed -nE 's/.* mean ([0-9.]+)us.*/\1/p' <<<"$line")"
}

shm_failed=0
lockstep_run() {  # SHM REP
  local shm=$1 rep=$2 flag=() line
  if [[ $shm == 1 ]]; then
    flag=(--shared-memory)
    if [[ $shm_failed == 1 ]]; then
      echo "shm_lockstep shm=1 rep=$rep failed=not_attempted_after_a_failed_run"
      return
    fi
  fi
  local work="$out/lockstep_shm$1_$2"
  line=$(timeout 200 "$bin/brids_lockstep_bench" --config deploy/config/sim_local.pbtxt \
    --agents 3 --iterations "$iters" --episodes "$eps" --domain 58 --agents-per-process 3 \
    --delivery listener "${flag[@]}" --deadline-s 150 --work-dir "$work" 2>>"$out/lockstep_shm_err.txt" |
    tail -1)
  if [[ $line == *frame_period_us=* ]]; then
    echo "shm_lockstep shm=$shm rep=$rep $line"
  else
    [[ $shm == 1 ]] && shm_failed=1
    local why
    why=$(grep -c 'still waiting for agents' "$work/launch_3.log" 2>/dev/null)
    echo "shm_lockstep shm=$shm rep=$rep failed=not_complete_after_150_s waiting_lines=${why:-0} log=$work/launch_3.log"
  fi
}

for rep in $(seq "$repeats"); do
  ddsperf_run 0 "$rep"
  ddsperf_run 1 "$rep"
  lockstep_run 0 "$rep"
  lockstep_run 1 "$rep"
done
