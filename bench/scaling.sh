#!/usr/bin/env bash
# OMP_NUM_THREADS scaling of the DEM step on the settled bed: runs bench_dem at 1, 2, 4, ... up to
# nproc threads and prints a table of particle-steps/s with the parallel efficiency.
#   bench/scaling.sh [build/release/bin/bench_dem] [extra benchmark args]
set -euo pipefail
bin=${1:-build/release/bin/bench_dem}
shift || true
[ -x "$bin" ] || { echo "scaling.sh: $bin not found (cmake --build --preset release)" >&2; exit 2; }
max=$(nproc)
threads=()
t=1
while [ "$t" -le "$max" ]; do threads+=("$t"); t=$((t * 2)); done
[ "${threads[-1]}" -ne "$max" ] && threads+=("$max")

declare -A rate
for t in "${threads[@]}"; do
  json=$(OMP_NUM_THREADS=$t OMP_PROC_BIND=close "$bin" --benchmark_format=json "$@" 2>/dev/null)
  # one "name items_per_second" pair per benchmark
  while read -r name ips; do rate["$name,$t"]=$ips; done < <(
    printf '%s\n' "$json" | awk -F'"' '/"name":/ {n=$4} /"items_per_second":/ {gsub(/[ ,:]/,"",$3); print n, $3}')
done
names=$(printf '%s\n' "${!rate[@]}" | cut -d, -f1 | sort -u)
printf '%-34s %8s %16s %10s %10s\n' benchmark threads particle-steps/s speedup efficiency
for n in $names; do
  base=${rate["$n,1"]}
  for t in "${threads[@]}"; do
    r=${rate["$n,$t"]}
    awk -v n="$n" -v t="$t" -v r="$r" -v b="$base" \
      'BEGIN { printf "%-34s %8d %16.4g %10.2f %9.0f%%\n", n, t, r, r / b, 100 * r / b / t }'
  done
done
