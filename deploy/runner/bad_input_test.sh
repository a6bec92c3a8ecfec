#!/usr/bin/env bash
# Bad input to the programs gives one clear line naming the place and exit status 2, never a
# crash: a malformed config, a malformed FIS file, an unknown strategy, a NaN parameter, an
# agent id not in the deployment.
# usage: bad_input_test.sh <bin dir> <source dir> <scratch dir>
set -uo pipefail
bin="$1" src="$2" tmp="$3"
mkdir -p "$tmp"
fail=0
expect() {  # expect <name> <status> <regex> -- command...
  local name="$1" want="$2" regex="$3"
  shift 4
  local out status
  out=$("$@" 2>&1)
  status=$?
  if [ "$status" -ne "$want" ] || ! grep -Eq "$regex" <<<"$out"; then
    echo "FAIL $name: status $status (want $want), output:"
    echo "$out" | tail -5
    fail=1
  else
    echo "ok   $name: $(grep -E "$regex" <<<"$out" | head -1)"
  fi
}
cfg="$src/deploy/config/sim_local.pbtxt"
printf 'world {\n  arena { width_mm: 2200 }\n  goal { x_mm: 15OO }\n}\n' >"$tmp/malformed.pbtxt"
expect malformed-config 2 "malformed.pbtxt:3:[0-9]+" -- "$bin/brids_inprocess" --config "$tmp/malformed.pbtxt" --quiet
expect missing-config 2 "no_such.pbtxt.*no such file" -- "$bin/brids_inprocess" --config "$tmp/no_such.pbtxt" --quiet
expect unknown-strategy 2 "sharing.strategy.*'nope'" -- "$bin/brids_inprocess" --config "$cfg" --set sharing.strategy=nope --quiet
expect nan-parameter 2 "world.insect.speed_mm.*finite" -- "$bin/brids_inprocess" --config "$cfg" --set world.insect.speed_mm=nan --quiet
expect out-of-range 2 "learning.q.alpha.*maximum" -- "$bin/brids_inprocess" --config "$cfg" --set learning.q.alpha=3 --quiet
sed 's/^1 3 3, 5 (1) : 1/1 3 3, 9 (1) : 1/' "$src/deploy/fuzzy/reward.fis" >"$tmp/bad_reward.fis"
cmp -s "$src/deploy/fuzzy/reward.fis" "$tmp/bad_reward.fis" && { echo "FAIL: the FIS corruption did not apply"; fail=1; }
expect malformed-fis 2 "bad_reward.fis" -- "$bin/brids_inprocess" --config "$cfg" --set learning.reward.fis_file="$tmp/bad_reward.fis" --quiet
expect unknown-agent-id 2 "agent-id 7 is not in this deployment" -- "$bin/brids_agent" --config "$cfg" --agent-id 7 --set runtime.domain_id=142
exit $fail
