#!/usr/bin/env bash
# Runs the libFuzzer harnesses of the input parsers (built by `cmake --preset fuzz && cmake --build
# --preset fuzz`), one after the other, each in one process on one core (nice 10):
#   tests/fuzz/run.sh BUILD_DIR SECONDS [RUNS]
# SECONDS: -max_total_time per harness (0: no limit); RUNS: -runs (default: no limit). Each starts
# from its seed corpus (tests/fuzz/case, tests/fuzz/calibrate) copied into BUILD_DIR/fuzz_corpus/, so
# the seeds in the tree stay as committed; crash/leak/timeout inputs go to BUILD_DIR/fuzz_artifacts/.
# An input running longer than 10 s counts as a hang; inputs are at most 1024 bytes (the seeds are the
# shipped cases without their comments, 350-870 bytes: toml11 costs ~4 us a byte under the sanitizers).
# ASan keeps no allocation stacks, fills no fresh allocation and quarantines 16 MB of freed memory
# instead of 256 (together 2x faster: toml11 allocates much, and page faults dominated); a crash, a
# leak or a use of recently freed memory is still caught and its stack printed; rerun a saved
# artifact with plain ASAN_OPTIONS=detect_leaks=1 for the allocation stacks.
# Prints libFuzzer's final statistics (executions,
# exec/s, peak RSS) and the last coverage line; exits non-zero on the first harness that fails.
set -euo pipefail
build=$(realpath "${1:?usage: run.sh BUILD_DIR SECONDS [RUNS]}")  # absolute: the harnesses chdir
seconds=${2:?usage: run.sh BUILD_DIR SECONDS [RUNS]}
runs=${3:--1}
src="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$build/fuzz_artifacts"
for pair in fuzz_case:case fuzz_calibrate_csv:calibrate; do
  exe=${pair%%:*}
  seeds=${pair##*:}
  corpus="$build/fuzz_corpus/$seeds"
  rm -rf "$corpus"
  mkdir -p "$corpus"
  cp "$src/$seeds"/* "$corpus/"
  log="$build/fuzz_artifacts/$exe.log"
  echo "== $exe: seeds $seeds/ ($(ls "$corpus" | wc -l) files), -max_total_time=$seconds -runs=$runs"
  set +e
  ASAN_OPTIONS=detect_leaks=1:malloc_context_size=0:max_malloc_fill_size=0:quarantine_size_mb=16 UBSAN_OPTIONS=print_stacktrace=1 \
    nice -n 10 "$build/bin/$exe" "$corpus" -max_total_time="$seconds" -runs="$runs" -timeout=10 \
    -max_len=1024 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/fuzz_artifacts/$exe-" \
    >"$log" 2>&1
  rc=$?
  set -e
  grep -E "^#[0-9]+.*(pulse|DONE|NEW|REDUCE)" "$log" | tail -1 || true
  grep -E "^(Done|stat::)" "$log" || true
  if [ "$rc" -ne 0 ]; then
    echo "$exe FAILED (exit $rc); the end of $log:"
    tail -40 "$log"
    exit "$rc"
  fi
done
