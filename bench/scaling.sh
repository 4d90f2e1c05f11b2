#!/usr/bin/env bash
# OMP_NUM_THREADS scaling of the DEM step on the settled bed: runs bench_dem at 1, 2, 4, ... up to
# nproc threads and prints a table of particle-steps/s with the parallel efficiency.
#   bench/scaling.sh [build/release/bin/bench_dem] [--rounds N] [--per-core] [--raw FILE]
#                    [benchmark args]
#
# A shared or virtual machine runs at different speeds from one minute to the next, so one run
# per thread count can compare a fast minute with a slow one. The thread counts are therefore
# run in N interleaved rounds (default 3): round 1 runs 1, 2, 4, ... threads, then round 2 again,
# and so on. The table gives, per thread count:
#   best        the highest rate of the rounds; speedup and efficiency compare best with best
#   median      the median rate of the rounds
#   paired eff  the efficiency within each round (against that round's 1-thread rate, measured
#               a few seconds before): the median and the range over the rounds
# With --per-core, every round also runs 1 thread pinned to each CPU in turn (taskset), and the
# table adds "vs cores": the rate at T threads over the sum of the 1-thread rates of the T CPUs
# the threads run on (OMP_PROC_BIND=close: the first T allowed CPUs), median over the rounds.
# It separates what the code loses in parallel from cores that are not equally fast (a VM's
# vCPUs on different core complexes, a laptop's performance and efficiency cores).
# A benchmark that reports bsp_eff (bench_dem's BM_IndependentBeds: one bed per thread, no shared
# data, run free and with a barrier after every step) gets a second table: the median and range
# over the rounds of the lockstep rate over the free rate, the efficiency the machine leaves a
# bulk-synchronous step loop at that thread count, however its data are shared. A benchmark that
# reports eff_paired (bench_dem's BM_ThreadsPaired: one bed stepped in alternating 0.1 s batches
# at 1 and at T threads, the median of neighbouring batches' rate_T / (T rate_1)) gets a third:
# the efficiency measured within seconds, so drifts slower than that cancel; and eff_best
# (the fastest T-thread batch over the fastest 1-thread batch) a fourth.
# With --raw FILE, every single measurement goes to FILE as well (written when the runs are done,
# through a temporary file and a rename), one line each: benchmark, round, what ran (a thread
# count, or cN for 1 thread pinned to the N-th allowed CPU), the time it started (UTC), items/s,
# and bsp_eff or eff_paired where the benchmark reports one; so a reader can see which rounds the
# machine ran slow in.
set -euo pipefail
bin=build/release/bin/bench_dem
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then
  bin=$1
  shift
fi
rounds=3
per_core=0
raw=""
args=()
while [ $# -gt 0 ]; do
  case $1 in
    --rounds)
      [ $# -ge 2 ] || { echo "scaling.sh: --rounds needs a number" >&2; exit 2; }
      rounds=$2
      shift 2
      ;;
    --per-core)
      per_core=1
      shift
      ;;
    --raw)
      [ $# -ge 2 ] || { echo "scaling.sh: --raw needs a file name" >&2; exit 2; }
      raw=$2
      shift 2
      ;;
    --raw=*)
      raw=${1#--raw=}
      [ -n "$raw" ] || { echo "scaling.sh: --raw needs a file name" >&2; exit 2; }
      shift
      ;;
    --rounds=*)
      rounds=${1#--rounds=}
      shift
      ;;
    *)
      args+=("$1")
      shift
      ;;
  esac
done
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "scaling.sh: --rounds: '$rounds' is not a positive integer" >&2; exit 2; }
if [ -n "$raw" ]; then
  rawdir=$(dirname -- "$raw")
  [ -d "$rawdir" ] && [ -w "$rawdir" ] ||
    { echo "scaling.sh: --raw $raw: directory $rawdir does not exist or is not writable" >&2; exit 2; }
fi
[ -x "$bin" ] || { echo "scaling.sh: $bin not found (cmake --build --preset release)" >&2; exit 2; }
# The CPUs this process may use (nproc alone would return OMP_NUM_THREADS when that is set).
max=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)
threads=()
t=1
while [ "$t" -le "$max" ]; do threads+=("$t"); t=$((t * 2)); done
[ "${threads[-1]}" -ne "$max" ] && threads+=("$max")
# The allowed CPUs in order ("0-3,8" -> 0 1 2 3 8), the first nproc of them.
cpus=()
IFS=, read -ra spans <<< "$(awk '/^Cpus_allowed_list/ {print $2}' /proc/self/status)"
for s in "${spans[@]}"; do
  if [[ $s == *-* ]]; then cpus+=($(seq "${s%-*}" "${s#*-}")); else cpus+=("$s"); fi
done
cpus=("${cpus[@]:0:$max}")

# One line per measurement: benchmark round threads items_per_second (and bsp_eff in $bsp);
# $stamps: benchmark round threads start time (UTC), for --raw.
results=$(mktemp)
bsp=$(mktemp)
peff=$(mktemp)
pbest=$(mktemp)
stamps=$(mktemp)
errors=$(mktemp)
trap 'rm -f "$results" "$bsp" "$peff" "$pbest" "$stamps" "$errors"' EXIT
# measure LABEL COLUMN ENV... : one benchmark run, its rates appended to $results under COLUMN.
measure() {
  local label=$1 column=$2 json start
  shift 2
  start=$(date -u +%H:%M:%S)
  if ! json=$(env "$@" "$bin" --benchmark_format=json ${args[@]+"${args[@]}"} 2>"$errors"); then
    echo "scaling.sh: $bin failed ($label):" >&2
    tail -n 5 "$errors" >&2
    exit 1
  fi
  printf '%s\n' "$json" | awk -F'"' -v r="$r" -v c="$column" \
    '/"name":/ {n=$4} /"items_per_second":/ {gsub(/[ ,:]/,"",$3); print n, r, c, $3}' >> "$results"
  printf '%s\n' "$json" | awk -F'"' -v r="$r" -v c="$column" -v s="$start" \
    '/"name":/ {n=$4} /"items_per_second":/ {print n, r, c, s}' >> "$stamps"
  printf '%s\n' "$json" | awk -F'"' -v r="$r" -v c="$column" \
    '/"name":/ {n=$4} /"bsp_eff":/ {gsub(/[ ,:]/,"",$3); print n, r, c, $3}' >> "$bsp"
  printf '%s\n' "$json" | awk -F'"' -v r="$r" -v c="$column" \
    '/"name":/ {n=$4} /"eff_paired":/ {gsub(/[ ,:]/,"",$3); print n, r, c, $3}' >> "$peff"
  printf '%s\n' "$json" | awk -F'"' -v r="$r" -v c="$column" \
    '/"name":/ {n=$4} /"eff_best":/ {gsub(/[ ,:]/,"",$3); print n, r, c, $3}' >> "$pbest"
}
for r in $(seq 1 "$rounds"); do
  for t in "${threads[@]}"; do
    echo "scaling.sh: round $r of $rounds, $t thread(s)" >&2
    measure "$t thread(s)" "$t" OMP_NUM_THREADS="$t" OMP_PROC_BIND=close
  done
  [ "$per_core" = 1 ] || continue
  for k in "${!cpus[@]}"; do
    echo "scaling.sh: round $r of $rounds, 1 thread on CPU ${cpus[$k]}" >&2
    measure "1 thread on CPU ${cpus[$k]}" "c$k" OMP_NUM_THREADS=1 taskset -c "${cpus[$k]}"
  done
done
[ -s "$results" ] || { echo "scaling.sh: no benchmark reported items_per_second (check --benchmark_filter)" >&2; exit 2; }
if [ -n "$raw" ]; then
  tmp=$(mktemp "$raw.XXXXXX")
  { echo "# benchmark round ran start_utc items_per_second ratio (bsp_eff or eff_paired, else -)"
    paste -d' ' "$stamps" "$results" |
      awk -v bf="$bsp" -v pf="$peff" '
        BEGIN { while ((getline l < bf) > 0) { split(l, a, " "); x[a[1] " " a[2] " " a[3]] = a[4] }
                while ((getline l < pf) > 0) { split(l, a, " "); x[a[1] " " a[2] " " a[3]] = a[4] } }
        { k = $1 " " $2 " " $3; print $1, $2, $3, $4, $8, (k in x ? x[k] : "-") }'; } > "$tmp"
  mv -f "$tmp" "$raw"
fi

# A benchmark with eff_paired alternates thread counts within a run, so its items/s is a mix of
# both: it has only its own table below.
awk -v rounds="$rounds" -v threads="${threads[*]}" -v cpus="${cpus[*]}" -v per_core="$per_core" -v pf="$peff" '
  function median(a, k,   i, j, x) {  # a[1..k], insertion sort
    for (i = 2; i <= k; ++i) { x = a[i]; for (j = i - 1; j >= 1 && a[j] > x; --j) a[j + 1] = a[j]; a[j + 1] = x }
    return k % 2 ? a[(k + 1) / 2] : 0.5 * (a[k / 2] + a[k / 2 + 1])
  }
  FILENAME == pf { mixed[$1] = 1; next }
  $1 in mixed { next }
  { rate[$1, $3, $2] = $4; if (!($1 in seen)) { seen[$1] = 1; names[++nn] = $1 } }
  END {
    nt = split(threads, T, " "); nc = split(cpus, C, " ")
    printf "%-40s %7s %12s %8s %6s %12s %20s", "benchmark", "threads", "best-rate", "speedup", "eff.", "median-rate", "paired eff. (range)"
    if (per_core) printf " %9s", "vs cores"
    printf "\n"
    for (q = 1; q <= nn; ++q) {
      name = names[q]; best1 = 0
      for (r = 1; r <= rounds; ++r) if ((name, 1, r) in rate && rate[name, 1, r] > best1) best1 = rate[name, 1, r]
      for (w = 1; w <= nt; ++w) {
        t = T[w]; best = 0; k = 0; ke = 0; kc = 0
        for (r = 1; r <= rounds; ++r) {
          if (!((name, t, r) in rate)) continue
          x = rate[name, t, r]; v[++k] = x; if (x > best) best = x
          if ((name, 1, r) in rate) {
            e[++ke] = 100 * x / rate[name, 1, r] / t
            lo = ke == 1 || e[ke] < lo ? e[ke] : lo; hi = ke == 1 || e[ke] > hi ? e[ke] : hi
          }
          sum = 0; all = per_core && t <= nc
          for (c = 0; c < t && all; ++c) if ((name, "c" c, r) in rate) sum += rate[name, "c" c, r]; else all = 0
          if (all) g[++kc] = 100 * x / sum
        }
        if (!k) continue
        printf "%-40s %7d %12.4g %8.2f %5.0f%% %12.4g %7.0f%% (%3.0f-%3.0f%%)", name, t, best, best / best1, 100 * best / best1 / t, median(v, k), median(e, ke), lo, hi
        if (per_core) { if (kc) printf " %8.0f%%", median(g, kc); else printf " %9s", "-" }
        printf "\n"
        delete v; delete e; delete g
      }
    }
    if (!per_core) exit
    printf "\n%-40s %7s %12s   (1 thread pinned to each CPU, median over the rounds)\n", "benchmark", "CPU", "rate"
    for (q = 1; q <= nn; ++q)
      for (c = 0; c < nc; ++c) {
        k = 0
        for (r = 1; r <= rounds; ++r) if ((names[q], "c" c, r) in rate) v[++k] = rate[names[q], "c" c, r]
        if (k) printf "%-40s %7s %12.4g\n", names[q], C[c + 1], median(v, k)
        delete v
      }
  }' "$peff" "$results"

# counter_table FILE TITLE HEADER: median and range over the rounds of a per-run ratio (bsp_eff,
# eff_paired) at each thread count run with OMP_NUM_THREADS (not the pinned runs).
counter_table() {
  [ -s "$1" ] || return 0
  awk -v threads="${threads[*]}" -v title="$2" -v header="$3" '
  function median(a, k,   i, j, x) {
    for (i = 2; i <= k; ++i) { x = a[i]; for (j = i - 1; j >= 1 && a[j] > x; --j) a[j + 1] = a[j]; a[j + 1] = x }
    return k % 2 ? a[(k + 1) / 2] : 0.5 * (a[k / 2] + a[k / 2 + 1])
  }
  $3 ~ /^[0-9]+$/ { b[$1, $3, ++k[$1, $3]] = $4; if (!($1 in seen)) { seen[$1] = 1; names[++nn] = $1 } }
  END {
    nt = split(threads, T, " ")
    printf "\n%-40s %7s %20s   (%s)\n", "benchmark", "threads", header, title
    for (q = 1; q <= nn; ++q)
      for (w = 1; w <= nt; ++w) {
        m = k[names[q], T[w]]
        if (!m) continue
        for (i = 1; i <= m; ++i) {
          v[i] = 100 * b[names[q], T[w], i]
          lo = i == 1 || v[i] < lo ? v[i] : lo; hi = i == 1 || v[i] > hi ? v[i] : hi
        }
        printf "%-40s %7d %7.0f%% (%3.0f-%3.0f%%)\n", names[q], T[w], median(v, m), lo, hi
        delete v
      }
  }' "$1"
}
counter_table "$bsp" "lockstep over free, no shared data" "bsp eff. (range)"
counter_table "$peff" "1 and T threads in alternating 0.1 s batches, median of neighbours" "in-run eff. (range)"
counter_table "$pbest" "the same batches, fastest T-thread over fastest 1-thread" "in-run best (range)"
