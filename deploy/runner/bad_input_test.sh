#!/usr/bin/env bash
# Bad input to the programs gives one clear line naming the place and exit status 2, never a
# crash: a malformed config, a malformed FIS file (a bad rule, declared counts that disagree with
# the file, a control byte), an unknown strategy, a NaN parameter, an agent id not in the
# deployment, a setting the distributed nodes do not implement.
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
# The greedy evaluation of saved policies (./brids run's last step) without them, or with a
# corrupt one: one line naming the file.
mkdir -p "$tmp/no_policies" "$tmp/bad_policies"
expect evaluate-missing-policy 2 "no_policies/policy_agent1.pb" -- "$bin/brids_inprocess" --config "$cfg" --evaluate "$tmp/no_policies"
printf 'not a policy' >"$tmp/bad_policies/policy_agent1.pb"
expect evaluate-corrupt-policy 2 "bad_policies/policy_agent1.pb" -- "$bin/brids_inprocess" --config "$cfg" --evaluate "$tmp/bad_policies"
sed 's/^1 3 3, 5 (1) : 1/1 3 3, 9 (1) : 1/' "$src/deploy/fuzzy/reward.fis" >"$tmp/bad_reward.fis"
cmp -s "$src/deploy/fuzzy/reward.fis" "$tmp/bad_reward.fis" && { echo "FAIL: the FIS corruption did not apply"; fail=1; }
expect malformed-fis 2 "bad_reward.fis" -- "$bin/brids_inprocess" --config "$cfg" --set learning.reward.fis_file="$tmp/bad_reward.fis" --quiet
# A .fis whose declared counts disagree with what it holds (one rule deleted: 68 of the declared
# 69), and one with a control byte in a name: every node that loads a .fis exits 2 with one line
# naming the file and the line, the byte escaped (\x07), never echoed raw.
grep -v '^3 1 1, ' "$src/deploy/fuzzy/reward.fis" >"$tmp/short_reward.fis"
sed "s/^Name='distance'/Name='dist\x07ance'/" "$src/deploy/fuzzy/reward.fis" >"$tmp/bel_reward.fis"
sed 's/^NumInputs=3/NumInputs=4/' "$src/deploy/fuzzy/expertise.fis" >"$tmp/bad_expertise.fis"
for f in short_reward bel_reward bad_expertise; do
  cmp -s "$src/deploy/fuzzy/${f#*_}.fis" "$tmp/$f.fis" && { echo "FAIL: the $f corruption did not apply"; fail=1; }
done
# expect_one <name> <regex> -- command...: exit 2, and exactly one line of the output names the
# file (the error: nothing else mentions it), no raw control byte anywhere.
expect_one() {
  local name="$1" regex="$2"
  shift 3
  expect "$name" 2 "$regex" -- "$@"
  local out
  out=$("$@" 2>&1)
  local file_lines
  file_lines=$(grep -c "$(sed -E 's/:.*//' <<<"$regex")" <<<"$out")
  if [ "$file_lines" -ne 1 ] || grep -q $'[\x01-\x08\x0b-\x1f]' <<<"$out"; then
    echo "FAIL $name: $file_lines lines name the file (want 1), or a raw control byte; output:"
    echo "$out" | cat -v | tail -5
    fail=1
  fi
}
fis_domain=(--set runtime.domain_id=126)
expect_one agent-rule-deleted "short_reward.fis:52:10: \\[System\\] NumRules=69 but the \\[Rules\\] section holds 68 rules" -- \
  "$bin/brids_agent" --config "$cfg" --agent-id 1 "${fis_domain[@]}" --set learning.reward.fis_file="$tmp/short_reward.fis"
expect_one agent-control-byte "bel_reward.fis:[0-9]+:11: a control byte \\\\x07" -- \
  "$bin/brids_agent" --config "$cfg" --agent-id 1 "${fis_domain[@]}" --set learning.reward.fis_file="$tmp/bel_reward.fis"
expect_one coordinator-num-inputs "bad_expertise.fis:[0-9]+:11: \\[System\\] NumInputs=4" -- \
  "$bin/brids_coordinator" --config "$cfg" "${fis_domain[@]}" --set sharing.expertise_fis_file="$tmp/bad_expertise.fis"
expect_one inprocess-rule-deleted "short_reward.fis:52:10: " -- \
  "$bin/brids_inprocess" --config "$cfg" --set learning.reward.fis_file="$tmp/short_reward.fis" --quiet
# Sharing within an episode (sharing.every_iterations) is in the in-process runner and the study
# only so far: the distributed deployment refuses it at load (the launcher, the coordinator and
# the agents), naming the setting; brids_inprocess runs it.
within=(--set sharing.every_iterations=50)
refusal="sharing.every_iterations: 50: sharing within an episode is only in the in-process runner and the study"
expect_one launch-share-within "$refusal" -- "$bin/brids_launch" --config "$cfg" "${within[@]}" --dry-run
expect_one coordinator-share-within "$refusal" -- "$bin/brids_coordinator" --config "$cfg" "${fis_domain[@]}" "${within[@]}"
expect_one agent-share-within "$refusal" -- "$bin/brids_agent" --config "$cfg" --agent-id 1 "${fis_domain[@]}" "${within[@]}"
expect inprocess-share-within 0 "." -- "$bin/brids_inprocess" --config "$cfg" "${within[@]}" \
  --set episode.episodes=1 --set episode.iterations=120 --json
expect unknown-agent-id 2 "agent-id 7 is not in this deployment" -- "$bin/brids_agent" --config "$cfg" --agent-id 7 --set runtime.domain_id=142
exit $fail
