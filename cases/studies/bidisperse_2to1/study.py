#!/usr/bin/env python3
"""The bi-disperse 2:1 consolidation study of the reference (sec. 4.3.4.2, Table 4.8, Figs.
4.13-4.15, Eqs. 4.10-4.12; issue 22 point 4 (g)): the cases bidisperse_2to1_mb{0.25,0.5,0.75}.toml
beside this file (Sauter mean <d> = 250 um for all three), each run at the Reynolds numbers RE
(Re = rho U <d> / mu, superficial U, the reading of cases/studies/consolidation/), eps/eps_d
(void_fraction_top after / before the flow) against Eqs. 4.10-4.12, with Beetstra's poly-disperse
factor in the Model A reading (the default) and, with --poly seed, the seed's Eq. 2.11.

    /usr/bin/python3 cases/studies/bidisperse_2to1/study.py CAKEFLOW OUT [--check] [--mb 0.25,...]
        [--re 5,10,...] [--poly model_a|seed] [--jobs N] [--threads T] [--reuse]
        [--png OUT/bidisperse_2to1.png]

Each mixture runs through `cakeflow sweep CASE --vary fluid.inlet_velocity=U1,U2,... --vary
drag.polydisperse=...` (OUT/mbX/runs.csv). --check exits 1 when a bound of BOUNDS (below, with
their reasons) is missed.
"""
import argparse
import csv
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
KEY = "fluid.inlet_velocity"
U_PER_RE = 1.03e-3 / (1010.0 * 250e-6)  # m/s per unit Re = rho U <d> / mu, <d> = 250 um
RE = [5.0, 10.0, 15.0, 21.0, 29.0, 36.5]
SEED_EPS_D = {"0.25": 0.393, "0.5": 0.378, "0.75": 0.379}  # Fig. 4.13 / Eqs. 4.10-4.12


def seed_eq(mb, re):
    """Eqs. 4.10-4.12, eps / eps_d at Re (5 <= Re <= 36.5). The text renders the minus signs of
    Eq. 4.10 as dots; they are read as in Eq. 4.8, whose coefficients its first branch repeats."""
    if mb == "0.25":
        if re < 21.0:
            return (0.998 - 0.01048 * re) / (1.0 - 0.0104 * re + 0.0000264 * re * re)
        return 0.947 - 0.000543 * re + 18.66 / (re * re)
    if mb == "0.5":
        return 0.954 - 0.00104 * re + 2.38 / (re * re)
    return 0.927 - 0.00102 * re + 1.66 / (re * re)


def points(out):
    """(Re, eps_d, eps/eps_d, status) of one mixture's runs, by Re."""
    res = []
    with open(os.path.join(out, "runs.csv")) as f:
        for row in csv.DictReader(f):
            re = float(row[KEY]) / U_PER_RE
            if row["status"] != "ok" or not row.get("void_fraction_top"):
                res.append((re, None, None, row["status"]))
                continue
            e0, e1 = float(row["void_fraction_top_before"]), float(row["void_fraction_top"])
            st = "ok" if row.get("steady") in ("True", "true", "1") else "not steady"
            res.append((re, e0, e1 / e0, st))
    return sorted(res, key=lambda p: p[0])


# Bounds of --check, with their reasons (docs/validation.md, "Bi-disperse 2:1 consolidation"):
#  * every run finished and its bed came to rest (status ok, steady);
#  * no bed loosens: eps/eps_d <= 1.002 (the top particle rising by 0.04 d);
#  * the dry bed eps_d within 0.045 of the seed's (Fig. 4.13): NOT the seed's value reproduced but
#    our measured offset bounded -- +0.026 at m_b 0.5 and +0.036 at m_b 0.75 (the seed's beds
#    densify to 0.378-0.379 with the big spheres, ours stay at 0.40-0.41; our mono-disperse dry
#    beds of 250 um are 0.016 looser than the seed's already, docs/validation.md), plus the
#    scatter of one small bed;
#  * more big spheres compact at least as much (the seed's Fig. 4.15): at the largest Re,
#    eps/eps_d(m_b 0.75) <= eps/eps_d(m_b 0.25) + 0.003 (the realization scatter of one bed).
# Eqs. 4.10-4.12 are reported beside ours, not asserted: the mono-disperse study does not reproduce
# Eq. 4.8 above Re 15 (docs/validation.md, consolidation study).
def check(results, log):
    fail = []

    def bound(ok, what):
        log("  %-4s %s" % ("ok" if ok else "MISS", what))
        if not ok:
            fail.append(what)

    for mb, pts in results.items():
        for re, e0, r, st in pts:
            bound(st == "ok", "m_b %s Re %.1f: run finished and at rest (%s)" % (mb, re, st))
            if r is None:
                continue
            bound(r <= 1.002, "m_b %s Re %.1f: eps/eps_d %.4f <= 1.002" % (mb, re, r))
            bound(abs(e0 - SEED_EPS_D[mb]) <= 0.045, "m_b %s: eps_d %.4f within 0.045 of the seed's "
                  "%.3f" % (mb, e0, SEED_EPS_D[mb]))
    if "0.25" in results and "0.75" in results:
        a = [p for p in results["0.75"] if p[2] is not None]
        b = [p for p in results["0.25"] if p[2] is not None]
        if a and b:
            bound(a[-1][2] <= b[-1][2] + 0.003, "Re %.1f: eps/eps_d m_b 0.75 %.4f <= m_b 0.25 %.4f "
                  "+ 0.003" % (a[-1][0], a[-1][2], b[-1][2]))
    return fail


def plot(results, path, log):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("  matplotlib missing: no plot")
        return
    colours = {"0.25": "#1f77b4", "0.5": "#ff7f0e", "0.75": "#2ca02c"}
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    res = [5.0 + 0.25 * i for i in range(127)]
    for mb, pts in results.items():
        c = colours.get(mb, "k")
        ax.plot(res, [seed_eq(mb, r) for r in res], "-", color=c, lw=1.0,
                label="seed, Eqs. 4.10-4.12, $m_b$ %s" % mb)
        sel = [p for p in pts if p[2] is not None]
        ax.plot([p[0] for p in sel], [p[2] for p in sel], "o--", color=c,
                label="cakeflow, $m_b$ %s" % mb)
    ax.set_xlabel("Re = $\\rho_f U \\langle d \\rangle / \\eta_f$ (superficial U)")
    ax.set_ylabel("$\\varepsilon / \\varepsilon_d$")
    ax.set_title("Bi-disperse 2:1 consolidation ($\\langle d \\rangle$ = 250 um, $\\mu_s$ 0.6)")
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    log("  wrote " + path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cakeflow")
    ap.add_argument("out")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--mb", default="0.25,0.5,0.75")
    ap.add_argument("--re", default=None)
    ap.add_argument("--poly", default="model_a", choices=["model_a", "seed"])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--png", default=None)
    a = ap.parse_args()

    def log(s):
        print(s, flush=True)

    res = [float(x) for x in a.re.split(",")] if a.re else RE
    values = ["%.6g" % (r * U_PER_RE) for r in res]
    results = {}
    for mb in a.mb.split(","):
        case = os.path.join(HERE, "bidisperse_2to1_mb%s.toml" % mb)
        out = os.path.join(a.out, "mb%s" % mb)
        os.makedirs(out, exist_ok=True)
        if not (a.reuse and os.path.exists(os.path.join(out, "runs.csv"))):
            cmd = [a.cakeflow, "sweep", case, "--zip", "--vary", "%s=%s" % (KEY, ",".join(values)),
                   "--vary", "drag.polydisperse=%s" % ",".join([a.poly] * len(values)),
                   "--jobs", str(a.jobs), "--threads", str(a.threads), "--out", out, "--quiet"]
            log("  " + " ".join(cmd))
            r = subprocess.run(cmd)
            if r.returncode not in (0, 1):
                raise SystemExit("cakeflow sweep failed with exit code %d" % r.returncode)
        results[mb] = points(out)
        for re, e0, r, st in results[mb]:
            log("  m_b %s Re %5.1f  eps_d %s  eps/eps_d %s  Eq. 4.1x %.4f  %s" % (
                mb, re, "%.4f" % e0 if e0 else "-", "%.4f" % r if r else "-", seed_eq(mb, re), st))
    if a.png:
        plot(results, a.png, log)
    if a.check:
        fail = check(results, log)
        log("%d bound(s) missed" % len(fail) if fail else "all bounds met")
        return 1 if fail else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
