#!/usr/bin/env python3
"""Table 4.14's dry void fractions (seed sec. 4.4.5; issue 23): the dry beds of particles C, D, E
(sphericity 1 / 0.9303 / 0.8158, all d_pv = 302 um, mu_s 0.6), the cases packing_{C,D,E}.toml
beside this file, against the seed's eps_d = 0.41 / 0.408 / 0.462.

    /usr/bin/python3 cases/studies/clump_packing/study.py CAKEFLOW OUT [--quick] [--check]
        [--particles C,D,E] [--seeds N] [--jobs N] [--threads T] [--set KEY=VALUE ...]

Each particle runs through `cakeflow sweep CASE --seeds N --out OUT/P` (N pours from random.seed
= 1..N; OUT/P/runs.csv and points.csv: mean and standard error); with N = 1 (the default) the
case's own seed. Printed per particle: void_fraction_bulk (the bulk slab, 3 d_pv from the bottom
and from the top particle centre) and void_fraction_top (the seed's measure, sec. 4.3.1.2: solid
volume over the box up to the top particle centre), each the union volume of the clumps.

The full beds (the cases as shipped, 1.5858 g each: 43,980 particles of d_pv 302 um, 20 d_pv x
20 d_pv, a bed of about 98 d_pv) are the `long` test: --check asserts |void_fraction_bulk -
eps_d| <= 0.01 (the issue's bound). The top measure is printed, not bounded: in a finite bed it
stands above the bulk by about 0.25-0.35 d_pv / H (docs/validation.md, "Clump beds"), about 0.003
here.

--quick: the small `validation` version, 600 bodies (or spheres) in a 6 d_pv x 6 d_pv column (a
bed of about 16 d_pv) of C and E (the two ends of the sphericity range), at time.dt = 1e-6 s
(below 0.4 x the Rayleigh time of the 120 um sub-spheres, 1.3e-6 s; half the steps of the seed's
5e-7 s). Its bound, from the measured small beds (docs/validation.md, "Clump beds": three seeds
lie up to 0.013 off): the bulk within 0.03 of eps_d for each, and E's bulk above C's by at least
0.02 (measured 0.042-0.053; the seed's difference is 0.052).
"""
import argparse
import csv
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SEED_EPS_D = {"C": 0.41, "D": 0.408, "E": 0.462}
SPHERICITY = {"C": 1.0, "D": 0.9303, "E": 0.8158}
FULL_BOUND = 0.01
QUICK_BOUND = 0.03
QUICK_ORDER = 0.02  # E's bulk above C's by at least this in the small beds
D_PV = 302e-6


def quick_sets(n=600, width=6):
    """A small column: n particles, width x width d_pv, poured from a nominal solid fraction 0.25."""
    w = width * D_PV
    h = n * 1.4421e-11 / 0.25 / (w * w)
    return ["species.particle.count=%d" % n,
            "domain.size=[%.6g,%.6g,%.6g]" % (w, w, h + 1.5e-3),
            "insertion.region_max=[%.6g,%.6g,%.6g]" % (w, w, h + 0.06e-3),
            "time.dt=1e-6", "time.end=0.4"]


def run_particle(cakeflow, out, p, sets, seeds, jobs, threads):
    case = os.path.join(HERE, "packing_%s.toml" % p)
    d = os.path.join(out, p)
    cmd = [cakeflow, "sweep", case, "--out", d, "--quiet"]
    if seeds > 1:
        cmd += ["--seeds", str(seeds)]
    cmd += ["--jobs", str(jobs)]
    if threads:
        cmd += ["--threads", str(threads)]
    for s in sets:  # a fixed override is a one-value axis of the sweep
        cmd += ["--vary", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("study.py: %s failed (%d): %s" % (" ".join(cmd), r.returncode, r.stderr.strip()))
    rows = list(csv.DictReader(open(os.path.join(d, "runs.csv"))))
    if not rows or any(row.get("status", "ok") not in ("ok", "") for row in rows):
        sys.exit("study.py: %s: a run failed (%s)" % (d, os.path.join(d, "runs.csv")))
    return rows


def mean(xs):
    return sum(xs) / len(xs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cakeflow")
    ap.add_argument("out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--particles", default=None)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()
    parts = (a.particles or ("C,E" if a.quick else "C,D,E")).split(",")
    sets = (quick_sets() if a.quick else []) + a.set
    os.makedirs(a.out, exist_ok=True)
    res = {}
    print("particle  psi     eps_d(seed)  bulk     top      n      H/d_pv  settled  wall_s")
    for p in parts:
        rows = run_particle(a.cakeflow, a.out, p, sets, a.seeds, a.jobs, a.threads)
        bulk = mean([float(r["void_fraction_bulk"]) for r in rows])
        top = mean([float(r["void_fraction_top"]) for r in rows])
        h = mean([float(r["bed_height"]) for r in rows]) / D_PV
        wall = sum(float(r["wall_time"]) for r in rows)
        settled = all(r["settled"] in ("true", "True", "1") for r in rows)
        res[p] = {"bulk": bulk, "top": top, "H_over_d": h, "wall_time": wall, "settled": settled,
                  "n_particles": rows[0]["n_particles"], "runs": len(rows)}
        print("%-8s  %.4f  %.3f        %.4f   %.4f   %-6s %.1f    %-7s  %.0f" %
              (p, SPHERICITY[p], SEED_EPS_D[p], bulk, top, rows[0]["n_particles"], h, settled,
               wall))
    with open(os.path.join(a.out, "study.json"), "w") as f:
        json.dump(res, f, indent=1)
    if not a.check:
        return 0
    bound = QUICK_BOUND if a.quick else FULL_BOUND
    bad = []
    for p, r in res.items():
        if not r["settled"]:
            bad.append("%s: not settled by time.end" % p)
        if abs(r["bulk"] - SEED_EPS_D[p]) > bound:
            bad.append("%s: void_fraction_bulk %.4f is not within %.2f of %.3f" %
                       (p, r["bulk"], bound, SEED_EPS_D[p]))
    if a.quick and "C" in res and "E" in res and res["E"]["bulk"] - res["C"]["bulk"] < QUICK_ORDER:
        bad.append("E's bulk %.4f is not above C's %.4f by %.2f" %
                   (res["E"]["bulk"], res["C"]["bulk"], QUICK_ORDER))
    for b in bad:
        print("FAIL " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
