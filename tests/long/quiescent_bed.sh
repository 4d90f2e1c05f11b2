#!/bin/sh
# Issue 4 (h): a settled bed placed at rest in quiescent liquid stays at rest. 500 glass spheres
# (250 um) are poured dry (cases/packing.toml), let settle 0.1 s in the glycerin-water of
# cases/packing_liquid.toml (buoyancy relaxes the contacts), then run 0.5 s more in the liquid:
# the largest particle and fluid speeds over that 0.5 s must stay below 1e-4 m/s.
# usage: quiescent_bed.sh CAKEFLOW OUTDIR
set -eu
bin=$1; out=$2; src=$(cd "$(dirname "$0")/../.." && pwd)
S="--set species.particle.count=500 --set domain.size=[2.25e-3,2.25e-3,6e-3] --set insertion.region_max=[2.25e-3,2.25e-3,5.9e-3]"
"$bin" run "$src/cases/packing.toml" --quiet --out "$out/dry" $S --set domain.top_wall=false >/dev/null
t0=$(sed -n 's/.*"sim_time": \([0-9.e+-]*\).*/\1/p' "$out/dry/summary.json")
t1=$(awk "BEGIN{print $t0 + 0.1}"); t2=$(awk "BEGIN{print $t0 + 0.6}")
"$bin" run "$src/cases/packing_liquid.toml" --quiet --out "$out/wet" $S --restart "$out/dry/checkpoint.h5" \
  --set experiment.min_time=100 --set time.end=$t1 >/dev/null
"$bin" run "$src/cases/packing_liquid.toml" --quiet --out "$out/rest" $S --restart "$out/wet/checkpoint.h5" \
  --set experiment.min_time=100 --set time.end=$t2 >/dev/null
# The speeds of the last 0.5 s: restarted_from's (the top-level ones cover the whole run, the pour too).
vp=$(sed -n '/"restarted_from"/s/.*"max_particle_speed": \([0-9.e+-]*\).*/\1/p' "$out/rest/summary.json")
vf=$(sed -n '/"restarted_from"/s/.*"max_fluid_speed": \([0-9.e+-]*\).*/\1/p' "$out/rest/summary.json")
echo "largest particle speed $vp m/s, largest fluid speed $vf m/s over 0.5 s (bound 1e-4)"
awk "BEGIN{exit !($vp < 1e-4 && $vf < 1e-4)}"
