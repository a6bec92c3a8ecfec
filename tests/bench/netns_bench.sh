#!/usr/bin/env bash
# N learners (default 100) over 4 simulated machines against the same N on one host. Not a
# test; needs root (ip netns), and says so and exits 0 without it.
#
#   tests/bench/netns_bench.sh BIN_DIR [AGENTS] [ITERATIONS] [EPISODES] [-- dotted.path=value ...]
#
# Machines: 4 network namespaces, each joined by a veth pair to one bridge (in a 5th namespace),
# addresses 10.233.0.1..4/24, unicast discovery peers as in deploy/config/two_machine_sim.pbtxt.
# Machine 1 runs the simulator, the coordinator, the observer (brids_lockstep_bench) and a
# quarter of the learners; machines 2..4 a quarter each. Each machine's learners are hosted by
# ONE brids_agent process (a launch entry agent_ids "a-b": brids_agent --agent-ids a-b), every
# learner still its own participant; BRIDS_NETNS_ONE_PROCESS_PER_LEARNER=1 runs one process per
# learner instead (the layout that did not converge at 100 learners, tests/bench/README.md). The
# same run on one host: the same launch list on loopback. Settings after -- go to every node
# (e.g. runtime.network.lease_duration_s=10 runtime.liveliness_lease_s=5). Prints, for each,
#   BENCH netns where=4ns|1host agents=N processes=P start_s=... frame_period_us=...
#         frame_median_us=... merge_ms=... rss_agent_kib=... packets_per_frame=...
#         packets_per_frame_all=...
# start_s: launch -> frame 0 (every participant matched). rss_agent_kib: the largest agent
# process (VmHWM). Packets: the machines' veth ends' transmitted packets (4ns) or the UDP datagrams
# sent in the one-host run's own namespace (1host, loopback only: no other traffic counted); packets_per_frame from frame 0 of episode 2 to the last final frame
# (steady state, merges included, start-up discovery not), packets_per_frame_all over the whole
# run. BRIDS_NETNS_WHERE=4ns or 1host runs only that one; BRIDS_NETNS_KEEP=1 keeps the logs.
# The 4-namespace run sizes the participant indices for one machine's share of the learners
# (runtime.network.learners_per_machine = ceil(N/4); BRIDS_NETNS_LEARNERS_PER_MACHINE=0 sizes
# them for all N on every machine, as before 2026-12-24).
# BRIDS_NETNS_COORDINATOR_ALONE=1 (4ns only): the coordinator on a machine of its own (a 5th
# namespace, 10.233.0.5), and coordinator_rx_bytes_per_episode = its veth's received bytes over
# the same steady window (frame 0 of episode 2 to the last final frame: one episode's frames
# and one episode's collection of statistics and tables), e.g. with and without
# sharing.partial_sums=true (sharing.strategy=equal).
# Domain ids 54 (4ns) and 55 (1host). Both runs use a 4 x 4 m arena with the insect 1.5 m
# from the goal and a start ring of 150..900 mm (the default 150..350 mm ring holds ~50 e-pucks).
set -uo pipefail
usage="usage: netns_bench.sh BIN_DIR [AGENTS] [ITERATIONS] [EPISODES] [-- dotted.path=value ...]"
bin=${1:?$usage}
bin=$(cd "$bin" && pwd)
shift
positional=()
while [[ $# -gt 0 && $1 != -- ]]; do positional+=("$1"); shift; done
[[ ${1:-} == -- ]] && shift
sets=()
for s in "$@"; do sets+=(--set "$s"); done
agents=${positional[0]:-100}
iterations=${positional[1]:-50}
episodes=${positional[2]:-3}
one_per_learner=${BRIDS_NETNS_ONE_PROCESS_PER_LEARNER:-0}
where=${BRIDS_NETNS_WHERE:-both}
alone=${BRIDS_NETNS_COORDINATOR_ALONE:-0}
[[ $alone == 1 ]] && where=4ns
machines_n=4
[[ $alone == 1 ]] && machines_n=5
here=$(cd "$(dirname "$0")" && pwd)
config="$here/../../deploy/config/two_machine_sim.pbtxt"
local_config="$here/../../deploy/config/sim_local.pbtxt"
if [[ $(id -u) != 0 ]]; then
  echo "netns_bench.sh: skipped: creating network namespaces (ip netns) needs root" >&2
  exit 0
fi
work=$(mktemp -d /tmp/brids_netns_bench.XXXXXX)
tag=$$
bridge_ns="brids-nbr-$tag"
ns() { echo "brids-nb$1-$tag"; }
failed=0
cleanup() {
  for k in 0 1 2 3 4 5; do ip netns del "$(ns $k)" 2>/dev/null; done
  ip netns del "$bridge_ns" 2>/dev/null
  if [[ $failed == 0 && ${BRIDS_NETNS_KEEP:-0} != 1 ]]; then rm -rf "$work"; else
    echo "netns_bench.sh: logs kept in $work" >&2
  fi
}
trap cleanup EXIT

set -e
# Namespace 0: the one-host run, loopback only, so its UDP counter counts only its own traffic.
ip netns add "$(ns 0)"
ip -n "$(ns 0)" link set lo up
ip netns add "$bridge_ns"
ip -n "$bridge_ns" link add br0 type bridge
ip -n "$bridge_ns" link set br0 up
peers=""
for ((k = 1; k <= machines_n; k++)); do
  ip netns add "$(ns $k)"
  ip link add "nbv$k-$tag" type veth peer name "nbp$k-$tag"
  ip link set "nbv$k-$tag" netns "$(ns $k)"
  ip link set "nbp$k-$tag" netns "$bridge_ns"
  ip -n "$bridge_ns" link set "nbp$k-$tag" master br0 up
  ip -n "$(ns $k)" addr add "10.233.0.$k/24" dev "nbv$k-$tag"
  ip -n "$(ns $k)" link set "nbv$k-$tag" up
  ip -n "$(ns $k)" link set lo up
  peers+="${peers:+,}\"10.233.0.$k\""
done
set +e

# Agents 1..N in four ranges; machine 1 also runs the simulator and the coordinator. The launch
# list (the same for every machine and for the one-host run): one agent entry per machine.
machines=()
per=$(((agents + 3) / 4))
launch='{kind: "simulator" essential: true},{kind: "coordinator" essential: true exit_ends_run: true}'
processes=2
for k in 1 2 3 4; do
  first=$(((k - 1) * per + 1)) last=$((k * per < agents ? k * per : agents))
  ((first > last)) && continue
  only=""
  [[ $k == 1 ]] && only="simulator"
  [[ $k == 1 && $alone != 1 ]] && only+=",coordinator"
  if [[ $one_per_learner == 1 ]]; then
    for ((a = first; a <= last; a++)); do only+="${only:+,}agent:$a"; done
    processes=$((processes + last - first + 1))
  else
    ids=$first
    ((last > first)) && ids="$first-$last"
    launch+=",{kind: \"agent\" agent_ids: \"$ids\"}"
    only+="${only:+,}agent:$ids"
    processes=$((processes + 1))
  fi
  machines+=(--machine "$(ns $k):10.233.0.$k:$only")
done
if [[ $one_per_learner == 1 ]]; then
  launch+=',{kind: "agent"}'
fi
[[ $alone == 1 ]] && machines+=(--machine "$(ns 5):10.233.0.5:coordinator")
sets+=(--set "runtime.launch.node=$launch")
tx_packets() {
  local sum=0
  for k in 1 2 3 4; do
    sum=$((sum + $(ip netns exec "$(ns $k)" cat "/sys/class/net/nbv$k-$tag/statistics/tx_packets")))
  done
  echo $sum
}
udp_out() { ip netns exec "$(ns 0)" awk '/^Udp:/ && $2 ~ /^[0-9]/ { print $5 }' /proc/net/snmp; }
# The counters as commands brids_lockstep_bench runs at the start and end of its steady window.
cat >"$work/count_4ns.sh" <<EOS
sum=0
for k in 1 2 3 4; do
  n=\$(ip netns exec "brids-nb\$k-$tag" cat "/sys/class/net/nbv\$k-$tag/statistics/tx_packets") || exit 1
  sum=\$((sum + n))
done
echo \$sum
[ -e /run/netns/brids-nb5-$tag ] && ip netns exec brids-nb5-$tag cat /sys/class/net/nbv5-$tag/statistics/rx_bytes
exit 0
EOS
echo "awk '/^Udp:/ && \$2 ~ /^[0-9]/ { print \$5 }' /proc/net/snmp" >"$work/count_1host.sh"
world=(--set world.arena.width_mm=4000 --set world.arena.height_mm=4000 --set world.start.insect.x_mm=1500
  --set world.start.insect.y_mm=2500 --set world.start.robot_ring_max_mm=900)
field() { sed -nE "s/.*[ ^]$1=([^ ]+).*/\1/p" <<<" $2" | head -1; }
report() {  # WHERE LINE PACKETS
  local frames
  frames=$(field frames "$2")
  echo "BENCH netns where=$1 agents=$agents processes=$processes coordinator_alone=$alone start_s=$(field start_s "$2")" \
    "frame_period_us=$(field frame_period_us "$2") frame_median_us=$(field frame_median_us "$2")" \
    "merge_ms=$(field merge_ms "$2") rss_agent_kib=$(field rss_agent_kib "$2")" \
    "rss_coordinator_kib=$(field rss_coordinator_kib "$2") rss_simulator_kib=$(field rss_simulator_kib "$2")" \
    "packets_per_frame=$(awk -v p="$(field count_per_frame "$2")" 'BEGIN { if (p == "") print "n/a"; else printf "%.0f", p }')" \
    "packets_per_frame_all=$(awk -v p="$3" -v f="${frames:-0}" 'BEGIN { printf "%.0f", (f > 0 ? p / f : 0) }')" \
    "wakeups_per_frame=$(field wakeups_per_frame "$2") cpu_us_per_frame=$(field cpu_us_per_frame "$2")" \
    "load=$(cut -d' ' -f1 /proc/loadavg)" \
    "coordinator_rx_bytes_per_episode=$(field count_deltas "$2" | awk -F, '{ print ($2 == "" ? "n/a" : $2) }')"
}

if [[ $where != 1host ]]; then
before=$(tx_packets)
line=$(timeout 900 ip netns exec "$(ns 1)" "$bin/brids_lockstep_bench" --config "$config" \
  --agents "$agents" --iterations "$iterations" --episodes "$episodes" --domain 54 \
  --work-dir "$work/4ns" --set "runtime.network.interface=10.233.0.1" \
  --set "runtime.network.peers=$peers" --set 'run.out_dir="'"$work"'/4ns/out"' \
  --set "runtime.network.learners_per_machine=${BRIDS_NETNS_LEARNERS_PER_MACHINE:-$per}" \
  --count-command "${BRIDS_NETNS_COUNT_4NS-sh $work/count_4ns.sh}" "${world[@]}" "${sets[@]}" "${machines[@]}" | tail -1)
after=$(tx_packets)
if [[ -n $line ]]; then report 4ns "$line" $((after - before)); else
  failed=1
  echo "netns_bench.sh: the 4-namespace run failed" >&2
fi
fi

if [[ $where != 4ns ]]; then
before=$(udp_out)
line=$(timeout 900 ip netns exec "$(ns 0)" "$bin/brids_lockstep_bench" --config "$local_config" --agents "$agents" \
  --iterations "$iterations" --episodes "$episodes" --domain 55 --work-dir "$work/1host" \
  --set 'run.out_dir="'"$work"'/1host/out"' --count-command "sh $work/count_1host.sh" \
  "${world[@]}" "${sets[@]}" | tail -1)
after=$(udp_out)
if [[ -n $line ]]; then report 1host "$line" $((after - before)); else
  failed=1
  echo "netns_bench.sh: the one-host run failed" >&2
fi
fi
echo "(load: $(cut -d' ' -f1-3 /proc/loadavg))"
