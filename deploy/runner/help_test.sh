#!/usr/bin/env bash
# Command-line manners: every program a user runs answers --help with exit status 0, usage,
# examples and its exit codes; an unknown flag gets exactly one line on stderr and status 2.
# Test and benchmark programs are not user programs and are skipped.
# usage: help_test.sh <bin dir>
set -uo pipefail
bin="$1"
fail=0 checked=0
for exe in "$bin"/brids_*; do
  name=$(basename "$exe")
  case "$name" in
    *_tests | *_bench | brids_fuzz_*_replay | brids_independent_reader | brids_lockstep_collector | \
      brids_action_intruder | brids_mcap_interop) continue ;;  # test equipment
  esac
  [ -x "$exe" ] || continue
  checked=$((checked + 1))
  out=$("$exe" --help 2>&1)
  status=$?
  for want in "Examples:" "Exit codes"; do
    if [ "$status" -ne 0 ] || ! grep -q "$want" <<<"$out"; then
      echo "FAIL $name --help: status $status, no '$want' in:"
      echo "$out" | tail -3
      fail=1
    fi
  done
  err=$("$exe" --no-such-flag 2>&1 >/dev/null)
  status=$?
  lines=$(grep -c . <<<"$err")
  if [ "$status" -ne 2 ] || [ "$lines" -ne 1 ]; then
    echo "FAIL $name --no-such-flag: status $status (want 2), stderr ($lines lines):"
    echo "$err" | head -4
    fail=1
  fi
done
echo "$checked programs checked"
[ "$checked" -ge 15 ] || { echo "FAIL: only $checked programs found in $bin"; fail=1; }
exit $fail
