#!/usr/bin/env bash
# N learners (default 100) over 4 simulated machines against the same N on one host. Not a
# test; needs root (ip netns), and says so and exits 0 without it.
#
#   tests/bench/netns_bench.sh BIN_DIR [AGENTS] [ITERATIONS] [EPISODES]
#
# Machines: 4 network namespaces, each joined by a veth pair to one bridge (in a 5th namespace),
# addresses 10.233.0.1..4/24, unicast discovery peers as in deploy/config/two_machine_sim.pbtxt.
# Machine 1 runs the simulator, the coordinator, the observer (brids_lockstep_bench) and a
# quarter of the agents; machines 2..4 a quarter each (brids_launch --only agent:i,...). The
# same run on one host: brids_lockstep_bench on loopback. Prints, for each,
#   BENCH netns where=4ns|1host agents=N start_s=... frame_period_us=... frame_median_us=...
#         merge_ms=... rss_agent_kib=... packets_per_frame=...
# start_s: launch -> frame 0 (every participant matched). Packets: the machines' veth ends'
# transmitted packets (4ns) or the host's UDP datagrams sent (1host), over the frames published.
# Domain ids 48 (4ns) and 49 (1host). Both runs use a 4 x 4 m arena with the insect 1.5 m from
# the goal and a start ring of 150..900 mm (the default 150..350 mm ring holds ~50 e-pucks).
set -uo pipefail
bin=${1:?usage: netns_bench.sh BIN_DIR [AGENTS] [ITERATIONS] [EPISODES]}
bin=$(cd "$bin" && pwd)
agents=${2:-100}
iterations=${3:-50}
episodes=${4:-3}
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
  for k in 1 2 3 4; do ip netns del "$(ns $k)" 2>/dev/null; done
  ip netns del "$bridge_ns" 2>/dev/null
  if [[ $failed == 0 ]]; then rm -rf "$work"; else echo "netns_bench.sh: logs kept in $work" >&2; fi
}
trap cleanup EXIT

set -e
ip netns add "$bridge_ns"
ip -n "$bridge_ns" link add br0 type bridge
ip -n "$bridge_ns" link set br0 up
peers=""
for k in 1 2 3 4; do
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

# Agents 1..N in four ranges; machine 1 also runs the simulator and the coordinator.
machines=()
per=$(((agents + 3) / 4))
for k in 1 2 3 4; do
  only=""
  [[ $k == 1 ]] && only="simulator,coordinator"
  for ((a = (k - 1) * per + 1; a <= k * per && a <= agents; a++)); do only+="${only:+,}agent:$a"; done
  machines+=(--machine "$(ns $k):10.233.0.$k:$only")
done
tx_packets() {
  local sum=0
  for k in 1 2 3 4; do
    sum=$((sum + $(ip netns exec "$(ns $k)" cat "/sys/class/net/nbv$k-$tag/statistics/tx_packets")))
  done
  echo $sum
}
world=(--set world.arena.width_mm=4000 --set world.arena.height_mm=4000 --set world.start.insect.x_mm=1500
  --set world.start.insect.y_mm=2500 --set world.start.robot_ring_max_mm=900)
field() { sed -nE "s/.*[ ^]$1=([^ ]+).*/\1/p" <<<" $2" | head -1; }
report() {  # WHERE LINE PACKETS
  local frames
  frames=$(field frames "$2")
  echo "BENCH netns where=$1 agents=$agents start_s=$(field start_s "$2")" \
    "frame_period_us=$(field frame_period_us "$2") frame_median_us=$(field frame_median_us "$2")" \
    "merge_ms=$(field merge_ms "$2") rss_agent_kib=$(field rss_agent_kib "$2")" \
    "rss_coordinator_kib=$(field rss_coordinator_kib "$2") rss_simulator_kib=$(field rss_simulator_kib "$2")" \
    "packets_per_frame=$(awk -v p="$3" -v f="${frames:-0}" 'BEGIN { printf "%.0f", (f > 0 ? p / f : 0) }')"
}

before=$(tx_packets)
line=$(timeout 900 ip netns exec "$(ns 1)" "$bin/brids_lockstep_bench" --config "$config" \
  --agents "$agents" --iterations "$iterations" --episodes "$episodes" --domain 48 \
  --work-dir "$work/4ns" --set "runtime.network.interface=10.233.0.1" \
  --set "runtime.network.peers=$peers" --set 'run.out_dir="'"$work"'/4ns/out"' \
  "${world[@]}" "${machines[@]}" | tail -1)
after=$(tx_packets)
if [[ -n $line ]]; then report 4ns "$line" $((after - before)); else
  failed=1
  echo "netns_bench.sh: the 4-namespace run failed" >&2
fi

udp_out() { awk '/^Udp:/ && $2 ~ /^[0-9]/ { print $5 }' /proc/net/snmp; }
before=$(udp_out)
line=$(timeout 900 "$bin/brids_lockstep_bench" --config "$local_config" --agents "$agents" \
  --iterations "$iterations" --episodes "$episodes" --domain 49 --work-dir "$work/1host" \
  "${world[@]}" | tail -1)
after=$(udp_out)
if [[ -n $line ]]; then report 1host "$line" $((after - before)); else
  failed=1
  echo "netns_bench.sh: the one-host run failed" >&2
fi
echo "(load: $(cut -d' ' -f1-3 /proc/loadavg))"
