#!/usr/bin/env bash
# Side-by-side dry packing: LIGGGHTS 3.8 (../shared/peers/liggghts/pour.in) against cakeflow
# (cases/packing.toml), both measured by `cakeflow measure` / `cakeflow run` with the same
# definitions. Fails if any void fraction differs by more than 0.01 (the issue's acceptance).
#   tests/peer/liggghts_pour.sh CAKEFLOW_BINARY WORKDIR [N]
# Needs `liggghts` (./setup --peers). About 6 minutes of LIGGGHTS and 3 of cakeflow on 2 cores.
set -euo pipefail
bin=$(realpath "$1"); work=$2; n=${3:-3000}
src=$(cd "$(dirname "$0")/../.." && pwd)
peers=${CAKEFLOW_PEERS:-$src/../shared/peers/liggghts}
command -v liggghts >/dev/null || { echo "liggghts not installed (./setup --peers)"; exit 2; }
mkdir -p "$work" && cd "$work"
cp "$peers/pour.in" .
fail=0
printf '%-6s %-22s %10s %10s\n' mu quantity LIGGGHTS cakeflow
for mu in 0.1 0.3 0.6; do
  liggghts -in pour.in -var N "$n" -var mu "$mu" -var tag "mu$mu" > "liggghts_mu$mu.log"
  "$bin" measure "$src/cases/packing.toml" --liggghts-dump "final_mu$mu.dump" > "liggghts_mu$mu.json"
  "$bin" run "$src/cases/packing.toml" --quiet --out "cakeflow_mu$mu" \
    --set interaction.sliding_friction="$mu" --set species.particle.count="$n" > /dev/null
  for key in void_fraction_bulk void_fraction_top coordination_mean; do
    a=$(awk -F'[:,]' -v k="\"$key\"" '$1 ~ k {print $2}' "liggghts_mu$mu.json")
    b=$(awk -F'[:,]' -v k="\"$key\"" '$1 ~ k {print $2}' "cakeflow_mu$mu/summary.json")
    printf '%-6s %-22s %10.4f %10.4f\n' "$mu" "$key" "$a" "$b"
    if [ "$key" != coordination_mean ]; then
      awk -v a="$a" -v b="$b" 'BEGIN { d = a - b; exit !(d < -0.01 || d > 0.01) }' && { echo "  differs by more than 0.01"; fail=1; }
    fi
  done
done
exit $fail
