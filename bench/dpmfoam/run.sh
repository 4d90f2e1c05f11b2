#!/bin/bash
# DPMFoam (OpenFOAM v1912, Debian package `openfoam`) counterpart of bench/bench_coupled.cpp's
# BM_CoupledSedimentation: the same N spheres at the same positions, fluid, box, fluid step and
# (about) the same particle step; see docs/performance.md, "Coupled DEM-CFD (issue 4)".
#
#   bench/dpmfoam/run.sh [N=10000] [NP=1] [STEPS=20] [SKIP=3]
#
# N: particles (10000: 6 x 6 x 12 mm box, 100000: 18 x 18 x 12 mm); NP: MPI ranks (mpirun -np);
# STEPS: fluid steps of 5e-5 s to run; SKIP: first fluid steps left out of the timing (start-up,
# injection, first interaction lists). Needs bench_coupled for the positions: $BENCH_COUPLED
# (default: the first of /tmp/h3build/bin, build/release/bin that exists).
# Reports particle-steps/s = N x (particle sub-steps in the timed fluid steps) / wall time of those
# steps, the wall time taken from a time stamp on every log line.
set -euo pipefail
N=${1:-10000}
NP=${2:-1}
STEPS=${3:-20}
SKIP=${4:-3}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
if [ -z "${BENCH_COUPLED:-}" ]; then
  for b in /tmp/h3build/bin/bench_coupled "$ROOT/build/release/bin/bench_coupled"; do
    [ -x "$b" ] && BENCH_COUPLED=$b && break
  done
fi
[ -x "${BENCH_COUPLED:-}" ] || { echo "run.sh: build bench_coupled first (or set BENCH_COUPLED)" >&2; exit 2; }
case $N in
  10000) L=6; NXY=8 ;;
  100000) L=18; NXY=24 ;;
  *) echo "run.sh: N must be 10000 or 100000 (the boxes of bench_coupled)" >&2; exit 2 ;;
esac

# The Debian package's environment (WM_PROJECT_DIR etc.; its etc/ holds the global controlDict).
set +u
# shellcheck disable=SC1091
source /usr/share/openfoam/etc/bashrc 2>/dev/null  # its missing bin/ helpers only warn
set -u

WORK=${DPMFOAM_WORK:-/tmp/dpmfoam_bench}/n${N}_np${NP}
rm -rf "$WORK"
mkdir -p "$WORK"
cp -r "$HERE/0" "$HERE/constant" "$HERE/system" "$WORK/"
cd "$WORK"
sed -i "s/^L .*/L   $L;/; s/^NXY .*/NXY $NXY;/" system/blockMeshDict
END=$(python3 -c "print(f'{$STEPS * 5e-5:.8g}')")
sed -i "s/^endTime .*/endTime         $END;/" system/controlDict
sed -i "s/^numberOfSubdomains .*/numberOfSubdomains $NP;/; s/n (1 1 2)/n (1 1 $NP)/" system/decomposeParDict
"$BENCH_COUPLED" export-positions "$N" constant/kinematicCloudPositions

blockMesh > log.blockMesh 2>&1
STAMP='import sys, time
for line in sys.stdin:
    sys.stdout.write("%.6f %s" % (time.monotonic(), line)); sys.stdout.flush()'
if [ "$NP" -gt 1 ]; then
  decomposePar -force > log.decomposePar 2>&1
  for p in processor*; do cp constant/kinematicCloudPositions "$p/constant/"; done
  mpirun --allow-run-as-root --oversubscribe -np "$NP" DPMFoam -parallel 2>&1 | python3 -u -c "$STAMP" > log.DPMFoam
else
  DPMFoam 2>&1 | python3 -u -c "$STAMP" > log.DPMFoam
fi

python3 - "$N" "$NP" "$SKIP" log.DPMFoam <<'EOF'
import re, sys
n, np_, skip, log = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
steps = []  # per fluid step: [stamp at "Time =", sub-cycles, stamp at "ExecutionTime"]
parcels = 0
for line in open(log):
    t, _, text = line.partition(" ")
    t = float(t)
    if re.match(r"^Time = ", text):
        steps.append([t, 1, None])
    elif steps and "move-collide subCycles" in text:
        steps[-1][1] = int(text.split()[0])
    elif steps and text.startswith("ExecutionTime"):
        steps[-1][2] = t
    m = re.search(r"Current number of parcels\s*=\s*(\d+)", text)
    if m:
        parcels = int(m.group(1))
done = [s for s in steps if s[2] is not None]
if len(done) <= skip + 1 or parcels != n:
    sys.exit(f"run.sh: {len(done)} fluid steps finished, {parcels} parcels (want {n}); see {log}")
timed = done[skip:]
wall = timed[-1][2] - done[skip - 1][2] if skip > 0 else timed[-1][2] - timed[0][0]
sub = sum(s[1] for s in timed)
print(f"DPMFoam N={n} np={np_}: {len(timed)} timed fluid steps of 5e-5 s, {sub} particle sub-steps "
      f"(mean {sub / len(timed):.1f} per fluid step, particle dt {5e-5 * len(timed) / sub:.3g} s), "
      f"wall {wall:.2f} s, {wall / len(timed):.3f} s per fluid step")
print(f"particle_steps_per_second {n * sub / wall:.4g}")
EOF
