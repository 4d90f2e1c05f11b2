#!/usr/bin/env python3
"""The bi-disperse 4:1 cake study of the reference (sec. 4.3.4.1, Table 4.7, Fig. 4.11; issue 22
point 4 (g)): glass spheres of 160 um and 40 um mixed by mass, poured with and without JKR
adhesion (W_a 0 / 5 mJ/m^2), void fraction against the big-sphere mass fraction m_b, beside the
seed's values (Fig. 4.11 at the mono-disperse ends, as quoted in its text and docs/physics.md).

    /usr/bin/python3 cases/studies/bidisperse_4to1/study.py CAKEFLOW OUT [--quick] [--check]
        [--mu 0.6] [--jobs N] [--threads T] [--reuse] [--doc docs/validation.md]
        [--png docs/img/validation/bidisperse_4to1.png]

Two `cakeflow sweep` runs per friction value (OUT/muX/mix, OUT/muX/ends; runs.csv in each, one row
per run): the mixtures m_b : m_s = 0.5 : 0.5, 0.35 : 0.65, 0.25 : 0.75 of bidisperse_4to1.toml
(--zip over species.big.mass_fraction, species.small.mass_fraction, interaction.work_of_adhesion),
and the mono-disperse ends 1 : 0 and 0 : 1 of mono_ends.toml (--zip over the diameter, its DEM step
and W_a). Both are dry stand-ins for the reference's sedimentation in glycerin-water
(buoyancy-reduced gravity, no drag: docs/validation.md, "Bi-disperse 4:1", says why and what it
changes). --quick: the small version of the validation ctest (mu_s 0.6: the 40 um end with 250
spheres with and without adhesion, the 0.5 : 0.5 mixture without adhesion in a 2.5 d_b x 2.5 d_b
column).
--check exits 1 when a bound of BOUNDS (below, with their reasons) is missed. --doc rewrites the
table between the bidisperse-4to1 markers of docs/validation.md; --png draws eps against m_b
(needs matplotlib; skipped without it).
"""
import argparse
import csv
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
MIX = [(0.5, 0.5), (0.25, 0.75), (0.35, 0.65)]  # m_b : m_s of Table 4.7 (mixtures)
WA = ["0", "5e-3"]                              # J/m^2, Table 4.7
ENDS = [("160e-6", "8.4e-7", 1.0), ("40e-6", "2.1e-7", 0.0)]  # diameter, dt, m_b
# The seed's void fractions at the mono-disperse ends, mu_s 0.6 (sec. 4.3.4.1: the adhesion raises
# the 40 um end by 0.0562 and the 160 um end by 0.002; the 40 um adhesive value 0.495; Fig. 4.11
# as quoted in docs/physics.md, "Adhesive load"): {(m_b, W_a): eps}.
SEED = {(0.0, "0"): 0.439, (0.0, "5e-3"): 0.495, (1.0, "0"): 0.438, (1.0, "5e-3"): 0.440}
QUICK_MIX = [(0.5, 0.5)]
# The quick mixture is capped at 0.045 s of pour: its void fraction no longer changes after it (the
# same values as the settled pour at 0.05 s), and it is most of the small version's time.
QUICK_MIX_SETS = ["particles.total_mass=1.0e-7", "domain.size=[2.5,2.5,12.0]",
                  "insertion.region_max=[2.5,2.5,11.5]", "experiment.settle_velocity=3e-4",
                  "time.end=0.045"]
QUICK_ENDS = [("40e-6", "2.1e-7", 0.0)]
QUICK_END_SETS = ["species.particle.count=250", "domain.size=[5.0,5.0,20.0]",
                  "insertion.region_max=[5.0,5.0,19.5]"]
BEGIN = "<!-- bidisperse-4to1-study:begin (cases/studies/bidisperse_4to1/study.py --doc) -->"
END = "<!-- bidisperse-4to1-study:end -->"


def write_atomic(path, text):
    with open(path + ".part", "w") as f:
        f.write(text)
    os.replace(path + ".part", path)


def sweep(cakeflow, case, varies, out, jobs, threads, log):
    cmd = [cakeflow, "sweep", case, "--zip", "--jobs", str(jobs), "--threads", str(threads),
           "--out", out, "--quiet"]
    for k, vals in varies:
        cmd += ["--vary", "%s=%s" % (k, ",".join(vals))]
    log("  " + " ".join(cmd))
    r = subprocess.run(cmd)
    if r.returncode not in (0, 1):  # 1: some run failed; its row says so
        raise SystemExit("cakeflow sweep failed with exit code %d" % r.returncode)


def run_quick(cakeflow, case, rows, out, threads, sets, log):
    """The quick version: one `cakeflow run` per row (the sweep's columns in OUT/runs.csv)."""
    import json
    table = []
    for n, row in enumerate(rows):
        d = os.path.join(out, "runs", "%04d" % n)
        cmd = [cakeflow, "run", case, "--out", d, "--quiet", "--threads", str(threads)]
        for k, v in row:
            cmd += ["--set", "%s=%s" % (k, v)]
        for s in sets:
            cmd += ["--set", s]
        log("  " + " ".join(cmd))
        r = subprocess.run(cmd, capture_output=True, text=True)
        rec = {"run": "%04d" % n}
        rec.update(dict(row))
        rec["status"] = "ok" if r.returncode == 0 else "failed"
        p = os.path.join(d, "summary.json")
        if r.returncode == 0 and os.path.exists(p):
            with open(p) as f:
                s = json.load(f)
            for k in ("void_fraction_top", "void_fraction_bulk", "bed_height", "settled"):
                if k in s:
                    rec[k] = s[k]
        else:
            log("    failed (exit %d): %s" % (r.returncode, r.stderr.strip()[-400:]))
        table.append(rec)
    cols = []
    for rec in table:
        cols += [k for k in rec if k not in cols]
    lines = [",".join(cols)] + [",".join(str(rec.get(c, "")) for c in cols) for rec in table]
    write_atomic(os.path.join(out, "runs.csv"), "\n".join(lines) + "\n")


def read_rows(out):
    with open(os.path.join(out, "runs.csv")) as f:
        return list(csv.DictReader(f))


def value(row, key):
    v = row.get(key, "")
    return float(v) if v not in ("", None) else None


def interior(out, row, dmax):
    """The interior void fraction: the mean of the slabs of the run's void fraction profile
    (result.h5, /profiles/void_fraction_particles) lying wholly between dmax above the filter and
    dmax below the bed height. The summary's bulk slab keeps 3 d_max from both ends, more than a
    mixture bed of 2.8 d_b has; the top-particle measure of so thin a bed is dominated by its loose
    top layer (docs/validation.md, "Bi-disperse 4:1")."""
    h = value(row, "bed_height")
    path = os.path.join(out, "runs", "%04d" % int(row["run"]), "result.h5")
    if h is None or not os.path.exists(path):
        return None
    try:
        import h5py
    except ImportError:
        return None
    with h5py.File(path, "r") as f:
        d = f["profiles/void_fraction_particles"]
        z0, w, eps = float(d.attrs["z_lo"]), float(d.attrs["bin_width"]), list(d[:])
    sel = [e for i, e in enumerate(eps) if z0 + i * w >= dmax - 1e-12 and
           z0 + (i + 1) * w <= h - dmax + 1e-12]
    return sum(sel) / len(sel) if sel else None


def points(mix_out, ends_out):
    """(m_b, W_a, eps top, eps interior, status) of every run, by W_a then m_b."""
    pts = []
    for row in read_rows(mix_out):
        pts.append((float(row["species.big.mass_fraction"]), row["interaction.work_of_adhesion"],
                    value(row, "void_fraction_top"), interior(mix_out, row, 160e-6),
                    row["status"]))
    for row in read_rows(ends_out):
        d = float(row["species.particle.diameter"])
        pts.append((1.0 if d > 1e-4 else 0.0, row["interaction.work_of_adhesion"],
                    value(row, "void_fraction_top"), interior(ends_out, row, d), row["status"]))
    norm = {"0": "0", "0.0": "0", "5e-3": "5e-3", "0.005": "5e-3"}
    pts = [(mb, norm.get(wa, wa), t, b, st) for mb, wa, t, b, st in pts]
    return sorted(pts, key=lambda p: (p[1], p[0]))


def lookup(pts, mb, wa):
    for p in pts:
        if abs(p[0] - mb) < 1e-9 and p[1] == wa and p[2] is not None:
            return p
    return None


# Bounds of --check, with their reasons (docs/validation.md, "Bi-disperse 4:1"):
#  * every run finished (status ok);
#  * the 40 um end: adhesion raises eps_top by at least 0.03 (the seed: +0.056; the stand-in of
#    docs/physics.md measured +0.085 at mu_r 0.002) -- the effect the study is about;
#  * the 160 um end: adhesion changes eps_top by less than 0.035 (the seed: +0.002; the stand-in's
#    faster impacts gave +0.028 at mu_r 0.002);
#  * without adhesion both ends within 0.015 of the seed's 0.438 / 0.439 in its top-particle
#    measure (measured -0.002 / -0.009: the stand-in's offset plus the seed-to-seed scatter of
#    0.005, docs/physics.md);
#  * without adhesion every mixture's interior packs denser than both ends' interiors by at least
#    0.02: the small spheres fill the big ones' voids, as in every bi-disperse packing of a large
#    size ratio (Shapiro and Probstein's among them); measured 0.06-0.08;
#  * with adhesion every mixture's interior is looser than without it (the adhesion acts through
#    the 40 um contacts, cohesion number 40 x the big ones', sec. 4.3.4.1); measured 0.07-0.10.
# --quick: the 40 um end's adhesion rise (>= 0.03; measured +0.076) and the 0.5 : 0.5 mixture's
# interior (no adhesion) at least 0.02 below the 40 um end's (measured 0.11 below).
def check(pts, quick, log):
    fail = []

    def bound(ok, what):
        log("  %-4s %s" % ("ok" if ok else "MISS", what))
        if not ok:
            fail.append(what)

    for mb, wa, t, i, st in pts:
        bound(st == "ok" and t is not None and i is not None,
              "m_b %.2f W_a %s: run finished, both measures (%s)" % (mb, wa, st))
    s0, s1 = lookup(pts, 0.0, "0"), lookup(pts, 0.0, "5e-3")
    if s0 and s1:
        bound(s1[2] - s0[2] >= 0.03, "40 um end: adhesion raises eps_top by %+.4f >= 0.03 (seed "
              "+0.056)" % (s1[2] - s0[2]))
    b0, b1 = lookup(pts, 1.0, "0"), lookup(pts, 1.0, "5e-3")
    if b0 and b1:
        bound(abs(b1[2] - b0[2]) < 0.035, "160 um end: adhesion changes eps_top by %+.4f, |.| < "
              "0.035 (seed +0.002)" % (b1[2] - b0[2]))
    if not quick:
        for p, seed in ((s0, 0.439), (b0, 0.438)):
            if p:
                bound(abs(p[2] - seed) <= 0.015, "m_b %.0f, no adhesion: eps_top %.4f within 0.015 "
                      "of the seed's %.3f" % (p[0], p[2], seed))
    ends = [p[3] for p in (s0, b0) if p and p[3] is not None]
    for mb, _ in (QUICK_MIX if quick else MIX):
        m0, m1 = lookup(pts, mb, "0"), lookup(pts, mb, "5e-3")
        if m0 and m0[3] is not None and ends:
            bound(m0[3] <= min(ends) - 0.02, "m_b %.2f, no adhesion: interior eps %.4f at least "
                  "0.02 below the ends' %.4f" % (mb, m0[3], min(ends)))
        if m0 and m1 and m0[3] is not None and m1[3] is not None:
            bound(m1[3] > m0[3], "m_b %.2f: adhesion loosens the interior (%.4f > %.4f)" % (
                mb, m1[3], m0[3]))
    return fail


def plot(results, path, log):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("  matplotlib missing: no plot")
        return
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    colours = {"0": "#1f77b4", "5e-3": "#d62728"}
    for mu, pts in results.items():
        for wa in WA:
            sel = [p for p in pts if p[1] == wa and p[2] is not None]
            lab = "W_a %s mJ/m$^2$" % ("0" if wa == "0" else "5")
            ax.plot([p[0] for p in sel], [p[2] for p in sel], "o-", color=colours[wa],
                    label="cakeflow, $\\mu_s$ %s, %s (top)" % (mu, lab))
            ax.plot([p[0] for p in sel], [p[3] for p in sel], "s:", color=colours[wa], ms=4,
                    alpha=0.6, label="cakeflow, $\\mu_s$ %s, %s (interior)" % (mu, lab))
    for (mb, wa), e in SEED.items():
        ax.plot([mb], [e], "k*" if wa == "0" else "kP", ms=10)
    ax.plot([], [], "k*", ms=10, label="seed, Fig. 4.11 ends, no adhesion")
    ax.plot([], [], "kP", ms=10, label="seed, Fig. 4.11 ends, W_a 5 mJ/m$^2$")
    ax.set_xlabel("big-sphere mass fraction $m_b$ (160 um; the rest 40 um)")
    ax.set_ylabel("void fraction $\\varepsilon$")
    ax.set_title("Bi-disperse 4:1 cakes (dry stand-in), with and without adhesion")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    log("  wrote " + path)


def doc_table(results, command):
    lines = [BEGIN, "", "| mu_s | m_b : m_s | W_a [mJ/m^2] | eps top (ours) | eps interior (ours) | "
             "seed (Fig. 4.11) | status |", "|---|---|---|---|---|---|---|"]
    for mu, pts in results.items():
        for mb, wa, t, b, st in pts:
            seed = SEED.get((mb, wa)) if mu == "0.6" else None
            lines.append("| %s | %.2f : %.2f | %s | %s | %s | %s | %s |" % (
                mu, mb, 1.0 - mb, "0" if wa == "0" else "5", "%.4f" % t if t is not None else "",
                "%.4f" % b if b is not None else "", "%.3f" % seed if seed else "", st))
    lines += ["", "(`%s`.)" % command, "", END]
    return "\n".join(lines)


def write_doc(path, table, log):
    with open(path) as f:
        text = f.read()
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + table + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n" + table + "\n"
    write_atomic(path, text)
    log("  wrote the table into " + path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cakeflow")
    ap.add_argument("out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--mu", default="0.6")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reuse", action="store_true",
                    help="take OUT/muX/*/runs.csv as they are where they exist")
    ap.add_argument("--doc", default=None)
    ap.add_argument("--png", default=None)
    a = ap.parse_args()

    def log(s):
        print(s, flush=True)

    mix = QUICK_MIX if a.quick else MIX
    ends = QUICK_ENDS if a.quick else ENDS
    results = {}
    for mu in a.mu.split(","):
        base = os.path.join(a.out, "mu%s" % mu)
        mix_out, ends_out = os.path.join(base, "mix"), os.path.join(base, "ends")
        mix_rows = [[("species.big.mass_fraction", "%g" % mb), ("species.small.mass_fraction",
                     "%g" % ms), ("interaction.work_of_adhesion", wa),
                     ("interaction.sliding_friction", mu)]
                    for wa in (WA[:1] if a.quick else WA) for mb, ms in mix]
        end_rows = [[("species.particle.diameter", d), ("time.dt", dt),
                     ("interaction.work_of_adhesion", wa), ("interaction.sliding_friction", mu)]
                    for wa in WA for d, dt, _ in ends]
        for case, rows, out, sets in (("mono_ends.toml", end_rows, ends_out, QUICK_END_SETS),
                                      ("bidisperse_4to1.toml", mix_rows, mix_out, QUICK_MIX_SETS)):
            os.makedirs(out, exist_ok=True)
            if a.reuse and os.path.exists(os.path.join(out, "runs.csv")):
                log("mu_s %s, %s: reused" % (mu, case))
            elif a.quick:
                log("mu_s %s, %s: cakeflow run per point" % (mu, case))
                run_quick(a.cakeflow, os.path.join(HERE, case), rows, out, a.threads, sets, log)
            else:
                log("mu_s %s, %s: cakeflow sweep" % (mu, case))
                varies = [(k, [r[i][1] for r in rows]) for i, (k, _) in enumerate(rows[0])]
                sweep(a.cakeflow, os.path.join(HERE, case), varies, out, a.jobs, a.threads, log)
        results[mu] = points(mix_out, ends_out)
        for mb, wa, t, b, st in results[mu]:
            log("  m_b %.2f  W_a %-4s  eps top %s interior %s  seed %s  %s" % (
                mb, wa, "%.4f" % t if t is not None else "-", "%.4f" % b if b is not None else "-",
                SEED.get((mb, wa), "-") if mu == "0.6" else "-", st))
    if a.png:
        plot(results, a.png, log)
    if a.doc:
        cmd = "/usr/bin/python3 cases/studies/bidisperse_4to1/study.py build/release/bin/cakeflow OUT"
        write_doc(a.doc, doc_table(results, cmd + (" --quick" if a.quick else "") +
                                   " --doc docs/validation.md"), log)
    if a.check:
        fail = []
        for mu, pts in results.items():
            fail += check(pts, a.quick, log)
        log("%d bound(s) missed" % len(fail) if fail else "all bounds met")
        return 1 if fail else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
