#!/usr/bin/env python3
"""Draws the two settling figures of docs/validation.md (issue 21, points 4 (c) and 6):

    python3 docs/plot_settling.py laws OUT/settling_laws.csv docs/img/validation/settling_laws.png
    python3 docs/plot_settling.py suspension OUT/beetstra/suspension_beetstra.csv \
        [OUT/suspension.csv] docs/img/validation/suspension_beetstra.png

`laws`: the terminal velocity of an isolated sphere (eps = 1, unbounded fluid) under each drag law
of cakeflow, divided by that on the standard drag curve (Turton and Levenspiel 1986,
C_D = 24/Re (1 + 0.173 Re^0.657) + 0.413 / (1 + 16300 Re^-1.09)), from Re 0.1 to 1000 (curves),
and the coupled runs of `validate_settling_laws full` (markers; CSV written by that driver). The
laws are transcribed here from include/cakeflow/laws/drag.hpp (Beetstra Eqs. 2.10-2.13, Ergun
Eq. 2.31 as corrected in docs/physics.md, Fand's ranges, Di Felice 1994, Gidaspow = Wen-Yu above
eps 0.8). The curves depend on the Archimedes number only; the sphere is rho_p / rho_f = 2.5 as in
the runs.

`suspension`: v_s / u_t against eps for the periodic suspensions of `validate_suspension OUT
beetstra` (Beetstra) and `validate_suspension OUT` (Di Felice), with Beetstra's Model-A prediction
v_s = u_Stokes eps / F(eps, Re) (tests/validate_suspension.cpp) and Richardson-Zaki u_t eps^n.

Needs matplotlib (Debian: python3-matplotlib).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LAWS = ["beetstra", "ergun", "ergun_fand", "di_felice", "gidaspow"]
COLOURS = {"beetstra": "#1f77b4", "ergun": "#d62728", "ergun_fand": "#ff7f0e",
           "di_felice": "#2ca02c", "gidaspow": "#9467bd"}


def beetstra_f(eps, re):
    s = 1.0 - eps
    f = 10.0 * s / eps**2 + eps**2 * (1.0 + 1.5 * math.sqrt(s))
    if re > 0.0:
        f += (0.413 * re / (24.0 * eps**2) * (1.0 / eps + 3.0 * eps * s + 8.4 * re**-0.343)
              / (1.0 + 10.0 ** (3.0 * s) * re ** (-0.5 - 2.0 * s)))
    return f


def drag_k(law, eps, d, mu, rho, v):
    """k [kg/(m^3 s)], the drag per unit particle volume and unit slip (drag.hpp)."""
    re = eps * rho * v * d / mu
    if law == "beetstra":
        return 18.0 * mu * eps * beetstra_f(eps, re) / d**2
    if law in ("ergun", "ergun_fand"):
        a, b = 150.0, 1.75
        if law == "ergun_fand":
            a, b = (150.0, 1.75) if re < 5.0 else ((182.0, 1.92) if re <= 80.0 else (225.0, 1.61))
        return a * (1.0 - eps) * mu / (eps * d * d) + b * rho * v / d
    if law == "di_felice":
        a = 0.63 + 4.8 / math.sqrt(re)
        chi = 3.7 - 0.65 * math.exp(-0.5 * (1.5 - math.log10(re)) ** 2)
        return 0.75 * a * a * rho * eps * eps * v * eps**-chi / d
    if law == "gidaspow":
        cd = 24.0 / re * (1.0 + 0.15 * re**0.687) if re < 1000.0 else 0.44
        wen_yu = 0.75 * cd * v * rho * eps / d * eps**-2.65
        erg = 150.0 * (1.0 - eps) * mu / (eps * d * d) + 1.75 * rho * v / d
        phi = 0.5 + math.atan(262.5 * (eps - 0.8)) / math.pi
        return (1.0 - phi) * erg + phi * wen_yu
    # the standard drag curve (Turton-Levenspiel 1986)
    cd = 24.0 / re * (1.0 + 0.173 * re**0.657) + 0.413 / (1.0 + 16300.0 * re**-1.09)
    return 0.75 * cd * rho * v / d


def terminal(law, d, mu, rho_p=2500.0, rho_f=1000.0, g=9.81):
    w, lo, hi = (rho_p - rho_f) * g, 1e-9, 50.0
    for _ in range(200):
        m = 0.5 * (lo + hi)
        if drag_k(law, 1.0, d, mu, rho_f, m) * m > w:
            hi = m
        else:
            lo = m
    return 0.5 * (lo + hi)


def plot_laws(src, dst):
    d = 1e-3
    mus = [10 ** (-3.9 + 2.9 * i / 200.0) for i in range(201)]  # Re_t about 0.06 to 1500
    res, ratios = [], {law: [] for law in LAWS}
    for mu in mus:
        vs = terminal("standard", d, mu)
        res.append(1000.0 * vs * d / mu)
        for law in LAWS:
            ratios[law].append(terminal(law, d, mu) / vs)
    rows = list(csv.DictReader(open(src)))
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.axhspan(0.98, 1.02, color="0.9", label="standard curve +-2 %")
    ax.axhline(1.0, color="k", lw=0.8)
    for law in LAWS:
        ax.plot(res, ratios[law], color=COLOURS[law], label=law + " (isolated, eps = 1)")
        for hd, marker, fill in (("3", "o", COLOURS[law]), ("5", "s", "none")):
            pts = [r for r in rows if r["law"] == law and r["h_over_d"] == hd]
            ax.plot([float(r["re_target"]) for r in pts],
                    [float(r["coupled"]) / float(r["standard"]) for r in pts], marker, ms=6,
                    mfc=fill, mec=COLOURS[law], ls="none")
    ax.plot([], [], "ko", label="coupled, h/d_p = 3")
    ax.plot([], [], "ks", mfc="none", label="coupled, h/d_p = 5")
    ax.set_xscale("log")
    ax.set_ylim(0.4, 1.4)
    ax.set_xlim(0.05, 2000.0)
    ax.set_xlabel("Re_t on the standard drag curve")
    ax.set_ylabel("v_t / v_t(standard drag curve)")
    ax.set_title("One sphere settling: each drag law against Turton-Levenspiel (1986)")
    ax.legend(fontsize=7, ncol=2, loc="lower left")
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(dst, dpi=120)


def plot_suspension(beetstra_csv, di_felice_csv, dst):
    b = list(csv.DictReader(open(beetstra_csv)))
    f = list(csv.DictReader(open(di_felice_csv))) if di_felice_csv else []
    ut = float(b[0]["terminal_velocity"])
    # the case: 50 um glass (2500) in water (1000, 1e-3 Pa s)
    d, mu, rho, drho = 50e-6, 1e-3, 1000.0, 1500.0
    stokes = drho * 9.81 * d * d / (18.0 * mu)
    eps = [0.6 + 0.4 * i / 100.0 for i in range(101)]
    model_a = []
    for e in eps:
        v = e * stokes
        for _ in range(100):
            v = e * stokes / beetstra_f(e, rho * v * d / mu)
        model_a.append(v / ut)
    n = math.log(float(b[0]["richardson_zaki"]) / ut) / math.log(float(b[0]["eps"]))
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(eps, [e**n for e in eps], "k-", label="Richardson-Zaki eps^%.2f" % n)
    ax.plot(eps, model_a, "C0-", label="Beetstra, Model A: u_Stokes eps / F(eps, Re)")
    ax.plot(eps, [0.95 * m for m in model_a], "C0:", lw=0.8, label="Beetstra Model A +-5 %")
    ax.plot(eps, [1.05 * m for m in model_a], "C0:", lw=0.8)
    ax.plot([float(r["eps"]) for r in b], [float(r["suspension_velocity"]) / ut for r in b], "C0o",
            label="cakeflow, beetstra")
    if f:
        ax.plot([float(r["eps"]) for r in f], [float(r["suspension_velocity"]) / ut for r in f],
                "C2s", label="cakeflow, di_felice")
    ax.set_xlabel("mean void fraction eps")
    ax.set_ylabel("v_s / u_t (u_t on the standard drag curve, %.2f mm/s)" % (1e3 * ut))
    ax.set_title("Hindered settling, 50 um glass in water (Re_t 0.1)")
    ax.legend(fontsize=8)
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(dst, dpi=120)


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "laws":
        plot_laws(sys.argv[2], sys.argv[3])
    elif len(sys.argv) in (4, 5) and sys.argv[1] == "suspension":  # the Di Felice CSV optional
        plot_suspension(sys.argv[2], sys.argv[3] if len(sys.argv) == 5 else None, sys.argv[-1])
    else:
        sys.exit(__doc__)
