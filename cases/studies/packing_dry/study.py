#!/usr/bin/env python3
"""The dry packing study of the reference (sec. 4.3.3.6; issue 22 point 4 (a)): glass spheres of
250 um poured dry for mu_s 0.1 / 0.3 / 0.6, the cake's void fraction in the reference's measure
(void_fraction_top: the height of the topmost particle, sec. 4.3.1.2) against its 0.381 / 0.403 /
0.41, with our bulk-slab value beside it.

    /usr/bin/python3 cases/studies/packing_dry/study.py CAKEFLOW OUT [--quick] [--check]
        [--mu 0.6,0.3,0.1] [--jobs N] [--threads T] [--reuse]
        [--doc docs/validation.md] [--png FILE.png]

The full study is `cakeflow sweep packing_dry_seed.toml --vary interaction.sliding_friction=
0.6,0.3,0.1 --out OUT` (35,000 spheres, 0.716 g, a cake of about 55 d on 24 d x 24 d: the
reference's mass; its box is not given). --quick: the same sweep of packing_dry_small.toml (the
`validation` version: 500 spheres on 7 d x 7 d, a cake of about 9 d). OUT/runs.csv is the sweep's
(one row per run, every scalar of summary.json); OUT/packing_dry.csv is this study's table (mu_s,
seed value, ours top / bulk, top - seed, bed height, settled, wall time). --check exits 1 when a
bound of BOUNDS (below, with their reasons) is missed. --doc rewrites the table between the
packing-dry-study markers of docs/validation.md; --png draws eps against mu_s beside the seed's
values (needs matplotlib; skipped without it). --reuse takes OUT/runs.csv as it is.
"""
import argparse
import csv
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
KEY = "interaction.sliding_friction"
SEED = {"0.1": 0.381, "0.3": 0.403, "0.6": 0.41}  # sec. 4.3.3.6 (0.71 g of 250 um spheres)
SEED_TOL = 0.005  # issue 22 point 4 (a)
BEGIN = "<!-- packing-dry-study:begin (cases/studies/packing_dry/study.py --doc) -->"
END = "<!-- packing-dry-study:end -->"

# Bounds of --check (docs/validation.md, "Dry packing study"), with their reasons:
#  * every run settled (KE below N 1/2 m (1e-4 m/s)^2 before time.end), its largest overlap below
#    2 % of d (sec. 4.3.3.2), and its spin-damping rate x dt below 1 (the guard stops at 2;
#    measured 0.55-0.67 on 12 pours of the small bed at dt 5e-7 s, 0.81 from a 2.5 x taller
#    column);
#  * void_fraction_bulk - seed in [BULK_LO, BULK_HI] and void_fraction_top - seed in [TOP_LO,
#    TOP_HI]: our measured values with their pour-to-pour scatter. The seed's +/- 0.005 on the top
#    measure is reported beside it (met or not); where ours is outside it the bound asserts our
#    measurement honestly and docs/validation.md says why. quick (500 spheres, a 9.1-9.8 d cake):
#    mu_s 0.6 over 12 seeds top - seed +0.021 to +0.043, bulk - seed +0.005 to +0.019; mu_s 0.1 /
#    0.3 (seed 1) top +0.034 / +0.024, bulk +0.002 / +0.008; full (35,000 spheres): not yet
#    measured, the bounds are the prediction of docs/validation.md (top - seed +0.008 to +0.011
#    from our 3000-sphere bulk and the measured top-layer term 0.32 d / H) widened to hold the
#    seed's own +/- 0.005 and 0.009 above the largest predicted value;
#  * less friction packs denser: void_fraction_bulk (and, on the seed-sized bed, _top) rises from
#    mu_s 0.1 to 0.6 (quick: only 0.1 against 0.6, measured +0.040 bulk against a pour-to-pour
#    sd of 0.005; the top particle of a 9 d cake scatters by 0.008, too much to order three
#    single pours).
BOUNDS = {
    "quick": {"top": (0.0, 0.055), "bulk": (-0.01, 0.03), "trend": ("bulk",), "pairs": "ends"},
    "full": {"top": (-0.005, 0.02), "bulk": (-0.01, 0.02), "trend": ("top", "bulk"),
             "pairs": "all"},
}


def has_sweep(cakeflow):
    r = subprocess.run([cakeflow, "--help"], capture_output=True, text=True)
    return "sweep" in r.stdout + r.stderr


def run_sweep(cakeflow, case, mus, out, jobs, threads, log):
    cmd = [cakeflow, "sweep", case, "--vary", "%s=%s" % (KEY, ",".join(mus)), "--jobs", str(jobs),
           "--threads", str(threads), "--quiet", "--out", out]
    log("  " + " ".join(cmd))
    r = subprocess.run(cmd)
    if r.returncode not in (0, 1):  # 1: some run failed; its row says so
        raise SystemExit("cakeflow sweep failed with exit code %d" % r.returncode)


def num(row, key):
    v = row.get(key, "")
    return float(v) if v not in ("", None) else None


def points(out):
    """One dict per run of OUT/runs.csv, by mu_s."""
    res = []
    with open(os.path.join(out, "runs.csv")) as f:
        for row in csv.DictReader(f):
            mu = "%g" % float(row[KEY])
            res.append({
                "mu": mu, "status": row["status"], "seed": SEED.get(mu),
                "top": num(row, "void_fraction_top"), "bulk": num(row, "void_fraction_bulk"),
                "height": num(row, "bed_height"), "n": num(row, "n_particles"),
                "settled": row.get("settled") in ("true", "True", "1"),
                "sim_time": num(row, "sim_time"), "wall": num(row, "wall_time"),
                "overlap": num(row, "max_overlap_ratio"),
                "spin": num(row, "peak_spin_damping_dt"), "dt": num(row, "dt"),
            })
    return sorted(res, key=lambda p: float(p["mu"]))


def write_table(out, pts):
    path = os.path.join(out, "packing_dry.csv")
    cols = ["mu_s", "seed_void_fraction", "void_fraction_top", "void_fraction_bulk",
            "top_minus_seed", "top_minus_bulk", "bed_height_d", "n_particles", "settled",
            "settle_time_s", "wall_time_s", "max_overlap_ratio", "peak_spin_damping_dt", "status"]
    with open(path + ".part", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for p in pts:
            ok = p["top"] is not None
            w.writerow([p["mu"], p["seed"], p["top"], p["bulk"],
                        "%.4f" % (p["top"] - p["seed"]) if ok and p["seed"] else "",
                        "%.4f" % (p["top"] - p["bulk"]) if ok else "",
                        "%.2f" % (p["height"] / 250e-6) if p["height"] else "", p["n"],
                        p["settled"], p["sim_time"], p["wall"], p["overlap"], p["spin"],
                        p["status"]])
    os.replace(path + ".part", path)
    return path


def check(pts, quick, log):
    b = BOUNDS["quick" if quick else "full"]
    fail = []

    def bound(ok, what):
        log("  %-4s %s" % ("ok" if ok else "MISS", what))
        if not ok:
            fail.append(what)

    for p in pts:
        mu = p["mu"]
        bound(p["status"] == "ok" and p["settled"], "mu_s %s: run ok and settled (%s)" % (
            mu, p["status"]))
        if p["top"] is None:
            continue
        bound(p["overlap"] < 0.02, "mu_s %s: max_overlap_ratio %.4f < 0.02" % (mu, p["overlap"]))
        spin = p["spin"] if p["spin"] is not None else float("nan")
        bound(spin < 1.0, "mu_s %s: peak spin damping x dt %.3f < 1" % (mu, spin))
        if p["seed"] is None:
            continue
        for k in ("bulk", "top"):
            lo, hi = b[k]
            d = p[k] - p["seed"]
            extra = " (the seed's +/- %.3f: %s)" % (SEED_TOL, "met" if abs(d) <= SEED_TOL else
                                                    "not met") if k == "top" else ""
            bound(lo <= d <= hi, "mu_s %s: void_fraction_%s %.4f - seed %.3f = %+.4f in [%+.3f, "
                  "%+.3f]%s" % (mu, k, p[k], p["seed"], d, lo, hi, extra))
    ok = sorted([p for p in pts if p["top"] is not None], key=lambda p: float(p["mu"]))
    pairs = list(zip(ok, ok[1:])) if b["pairs"] == "all" else ([(ok[0], ok[-1])] if len(ok) > 1
                                                                 else [])
    for lo, hi in pairs:
        for k in b["trend"]:
            bound(hi[k] > lo[k], "void_fraction_%s rises from mu_s %s to %s (%.4f -> %.4f)" % (
                k, lo["mu"], hi["mu"], lo[k], hi[k]))
    return fail


def plot(pts, path, title, log):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("  matplotlib missing: no plot")
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ms = sorted(SEED, key=float)
    xs = [float(m) for m in ms]
    ax.errorbar(xs, [SEED[m] for m in ms], yerr=SEED_TOL, fmt="ks-", capsize=4,
                label="seed (sec. 4.3.3.6), $\\pm$ 0.005")
    ok = [p for p in pts if p["top"] is not None]
    ax.plot([float(p["mu"]) for p in ok], [p["top"] for p in ok], "o-", color="#1f77b4",
            label="cakeflow, top particle (seed's measure)")
    ax.plot([float(p["mu"]) for p in ok], [p["bulk"] for p in ok], "s:", color="#ff7f0e",
            label="cakeflow, bulk slab")
    ax.set_xlabel("sliding friction $\\mu_s$")
    ax.set_ylabel("void fraction $\\varepsilon$ of the dry cake")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    log("  wrote " + path)


def doc_table(pts, command):
    lines = [BEGIN, "", "| mu_s | seed | ours, top (seed's measure) | top - seed (tolerance 0.005) | "
             "ours, bulk | top - bulk | bed height | spheres | settled at | peak spin damping x dt "
             "| wall time (1 thread, loaded machine) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in pts:
        if p["top"] is None:
            lines.append("| %s | %s | | | | | | | | | %s |" % (p["mu"], p["seed"], p["status"]))
            continue
        lines.append("| %s | %s | **%.4f** | %+.4f | %.4f | %.4f | %.1f d | %d | %.3f s | %.2f | "
                     "%.0f s |" % (p["mu"], p["seed"], p["top"], p["top"] - p["seed"], p["bulk"],
                                   p["top"] - p["bulk"], p["height"] / 250e-6, p["n"],
                                   p["sim_time"], p["spin"] or 0.0, p["wall"]))
    lines += ["", "(`%s`.)" % command, "", END]
    return "\n".join(lines)


def write_doc(path, table, log):
    with open(path) as f:
        text = f.read()
    if BEGIN in text and END in text:
        a = text.index(BEGIN)
        b = text.index(END) + len(END)
        text = text[:a] + table + text[b:]
    else:
        text = text.rstrip("\n") + "\n\n" + table + "\n"
    with open(path + ".part", "w") as f:
        f.write(text)
    os.replace(path + ".part", path)
    log("  wrote the table into " + path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cakeflow")
    ap.add_argument("out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--mu", default="0.6,0.3,0.1")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--doc", default=None)
    ap.add_argument("--png", default=None)
    a = ap.parse_args()

    def log(s):
        print(s, flush=True)

    mus = a.mu.split(",")
    case = os.path.join(HERE, "packing_dry_small.toml" if a.quick else "packing_dry_seed.toml")
    os.makedirs(a.out, exist_ok=True)
    if not (a.reuse and os.path.exists(os.path.join(a.out, "runs.csv"))):
        if not has_sweep(a.cakeflow):
            raise SystemExit("%s has no sweep subcommand" % a.cakeflow)
        run_sweep(a.cakeflow, case, mus, a.out, a.jobs, a.threads, log)
    pts = points(a.out)
    for p in pts:
        if p["top"] is None:
            log("  mu_s %s: %s" % (p["mu"], p["status"]))
            continue
        log("  mu_s %s: top %.4f (seed %s, %+.4f)  bulk %.4f  H %.1f d  N %d  settled %s at "
            "%.3f s  overlap %.4f  spin x dt %.2f  wall %.0f s" % (
                p["mu"], p["top"], p["seed"], p["top"] - p["seed"], p["bulk"],
                p["height"] / 250e-6, p["n"], p["settled"], p["sim_time"], p["overlap"],
                p["spin"] or 0.0, p["wall"]))
    log("  wrote " + write_table(a.out, pts))
    name = os.path.basename(case)
    if a.png:
        plot(pts, a.png, "Dry packing, %s (%d spheres)" % (name, pts[0]["n"] or 0), log)
    if a.doc:
        cmd = "/usr/bin/python3 cases/studies/packing_dry/study.py build/release/bin/cakeflow OUT"
        cmd += (" --quick" if a.quick else "") + " --jobs 2 --doc docs/validation.md"
        if a.png:
            cmd += " --png " + a.png
        write_doc(a.doc, doc_table(pts, cmd), log)
    if a.check:
        fail = check(pts, a.quick, log)
        log("%d bound(s) missed" % len(fail) if fail else "all bounds met")
        return 1 if fail else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
