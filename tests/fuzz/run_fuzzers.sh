#!/usr/bin/env bash
# Real fuzzing with libFuzzer (clang), a separate command — never part of the test suite.
#
#   tests/fuzz/run_fuzzers.sh [--seconds N] [--merge] [target...]
#
# Builds every fuzz target with clang, libFuzzer, ASan and UBSan in build/fuzz, runs each for
# N seconds (default 60) on a copy of its committed corpus (plus deploy/config or deploy/fuzzy
# for the config and FIS targets), and reports new inputs and crashes. --merge minimises the
# new inputs into tests/fuzz/corpus/<target>/ (commit them). A crash leaves the input in
# build/fuzz/crashes/<target>/ and the script exits 1. `./brids fuzz` installs clang and
# libclang-rt-14-dev first and runs this.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SECONDS_EACH=60
MERGE=0
TARGETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECONDS_EACH="$2"; shift 2 ;;
    --merge) MERGE=1; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "error: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(sercom_client sercom_emulator actuator_line config_text fis_file)
case "$SECONDS_EACH" in ''|*[!0-9]*) echo "error: --seconds needs a whole number" >&2; exit 2 ;; esac

BUILD="$ROOT/build/fuzz"
FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g -O1"
if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DBRIDS_FUZZ=ON -DBRIDS_WERROR=OFF -DCMAKE_C_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS="$FLAGS" >/dev/null
fi
cmake --build "$BUILD" --target "${TARGETS[@]/#/brids_fuzz_}"

extra_seeds() {
  case "$1" in
    config_text) echo "$ROOT/deploy/config" ;;
    fis_file) echo "$ROOT/deploy/fuzzy" ;;
  esac
}

status=0
printf '%-16s %10s %8s %8s  %s\n' target runs "corpus" new result
for t in "${TARGETS[@]}"; do
  work="$BUILD/corpus/$t"
  crashes="$BUILD/crashes/$t"
  rm -rf "$work"
  mkdir -p "$work" "$crashes"
  committed="$ROOT/tests/fuzz/corpus/$t"
  before=$(find "$committed" -type f | wc -l)
  log="$BUILD/$t.log"
  result=ok
  # shellcheck disable=SC2046
  if ! "$BUILD/bin/brids_fuzz_$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$crashes/" "$work" "$committed" $(extra_seeds "$t") \
      >"$log" 2>&1; then
    result="CRASH (see $log, input in $crashes/)"
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  new=$(find "$work" -type f | wc -l)
  if [ "$MERGE" -eq 1 ] && [ "$result" = ok ]; then
    "$BUILD/bin/brids_fuzz_$t" -merge=1 "$committed" "$work" >>"$log" 2>&1
  fi
  printf '%-16s %10s %8s %8s  %s\n' "$t" "$runs" "$before" "$new" "$result"
done
exit $status
