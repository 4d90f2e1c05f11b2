#!/usr/bin/env python3
"""Draws the picture of docs/architecture.md: one coupling interval (the fluid step, then N_c fused
DEM steps, with the files that run each part), and the contact blocks of a 2-thread run (an
in-block pair, a cross-block pair and its halo record).

    python3 docs/plot_architecture.py docs/img/architecture.png

Needs matplotlib (Debian: python3-matplotlib). A schematic: no data are read.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Rectangle  # noqa: E402

FLUID = "#d8e8f6"
DEM = "#fbe3c8"
T0 = "#9cc3e6"
T1 = "#f4b183"
EDGE = "#404040"


def box(ax, x, y, w, h, title, detail, colour):
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.005,rounding_size=0.012",
                                facecolor=colour, edgecolor=EDGE, linewidth=0.9))
    ax.text(x + w / 2, y + h - 0.018, title, ha="center", va="top", fontsize=8.2,
            fontweight="bold")
    ax.text(x + w / 2, y + h - 0.058, detail, ha="center", va="top", fontsize=6.9,
            family="monospace", linespacing=1.25)


def arrow(ax, p, q, style="-|>", rad=0.0, colour=EDGE, lw=1.0, ls="-"):
    ax.add_patch(FancyArrowPatch(p, q, arrowstyle=style, mutation_scale=10, color=colour,
                                 linewidth=lw, linestyle=ls,
                                 connectionstyle=f"arc3,rad={rad}"))


def interval(ax):
    """Upper panel: the steps of one coupling interval, left to right."""
    ax.text(0.0, 0.985, "one coupling interval (host/simulation.cpp):  "
            "coupling.fluid_step(dt_f);  dem.advance(N_c);  observer",
            fontsize=9.5, fontweight="bold", va="top")
    w, h, gap = 0.185, 0.25, 0.018
    fluid = [
        ("1-2 deposit", "coupling.cpp\nsort by cell\nvoidfraction.cpp\n29 points, colours\n"
         "Eqs. 2.71-2.73"),
        ("3-4 drag", "fluid_sampling.cpp\ndrag.cpp (laws/drag)\nvoidfraction.cpp\n"
         "deposit_drag\nEqs. 2.10-2.16, 2.75"),
        ("5 predictor", "fluid.cpp\nfluid_predictor.cpp\nadvection, stress\ndrag implicit in u\n"
         "Eq. 2.75 split"),
        ("6-7 projection", "projection.cpp\nfluid_poisson.cpp\npressure_cg.cpp or\n"
         "fluid_multigrid.cpp\nu = u* - a grad p"),
        ("8 sample", "coupling.cpp\nfluid_sampling.cpp\nfluid frozen for\nN_c DEM steps\n"
         "Eqs. 2.8-2.9; 2.66"),
    ]
    y_f = 0.60
    ax.text(0.0, y_f + h + 0.045, "fluid step, every N_c = fluid_dt / dt DEM steps "
            "(Eq. 2.65), host threads", fontsize=8.5, color="#1f4e79")
    for k, (t, d) in enumerate(fluid):
        x = k * (w + gap)
        box(ax, x, y_f, w, h, t, d, FLUID)
        if k:
            arrow(ax, (x - gap, y_f + h / 2), (x, y_f + h / 2))
    dem = [
        ("9 open", "integrate.cpp\nkick_drift_blocks\nhalf-kick, drift\nskin / near maxima\n"
         "Eqs. 2.32-2.33"),
        ("10-11 lists", "dem.cpp, binning.cpp\ncontact_list.cpp\nrebuild: moved skin/2\n"
         "near list: margin/2\n(most steps: neither)"),
        ("12 contact pass", "contact_pass.cpp\nper block: SIMD\ndistance, runs of 128\n"
         "law (laws/contact)\nEqs. 2.34-2.56"),
        ("13 end and open", "integrate.cpp\ncontact_halo_step\nhalo sums, fluid force\n"
         "closing half-kick\n+ next step's open"),
        ("14 rebalance", "loop_split.hpp\nsmoothed block times\nboundaries move if\n"
         "step > 2 % shorter\n(no result changes)"),
    ]
    y_d = 0.14
    ax.text(w / 2 + 0.012, y_d + h + 0.045, "DEM step, N_c times per interval (host/dem.cpp "
            "DemSystem::advance); 9 runs only at a batch's first step, fused into 13 after",
            fontsize=8.5, color="#843c0c")
    for k, (t, d) in enumerate(dem):
        x = k * (w + gap)
        box(ax, x, y_d, w, h, t, d, DEM)
        if k:
            arrow(ax, (x - gap, y_d + h / 2), (x, y_d + h / 2))
    x_last = 4 * (w + gap)
    # Fluid step -> the first DEM step, around the DEM row's label; the last DEM step back to
    # the list checks of the next (the fused loop).
    y_c = 0.51
    ax.plot([x_last + w / 2, x_last + w / 2, w / 2], [y_f, y_c, y_c], color=EDGE, lw=1.1)
    arrow(ax, (w / 2, y_c), (w / 2, y_d + h), lw=1.1)
    x14, x10 = 4 * (w + gap) + w / 2, (w + gap) + w / 2
    ax.plot([x14, x14, x10], [y_d, 0.06, 0.06], color="#843c0c", lw=1.1)
    arrow(ax, (x10, 0.06), (x10, y_d), colour="#843c0c", lw=1.1)
    ax.text((x10 + x14) / 2, 0.075, "next step, N_c times: 10-11 (if needed), 12, 13, 14",
            fontsize=7.5, color="#843c0c", ha="center")
    ax.set_xlim(-0.01, 5 * w + 4 * gap + 0.01)
    ax.set_ylim(0.0, 1.0)
    ax.axis("off")


def blocks(ax):
    """Lower panel: 8 contact blocks of consecutive (Morton-ordered) particles, 2 threads."""
    ax.text(0.0, 0.99, "contact blocks (n/8 consecutive particles, 128-2048) and the threads' "
            "split (LoopSplit): one writer per datum, no atomics", fontsize=9.5,
            fontweight="bold", va="top")
    nb, bw, y0, bh = 8, 0.115, 0.50, 0.17
    x0 = 0.02
    split = 4
    for b in range(nb):
        x = x0 + b * bw
        ax.add_patch(Rectangle((x, y0), bw * 0.97, bh, facecolor=T0 if b < split else T1,
                               edgecolor=EDGE, linewidth=0.8))
        ax.text(x + bw * 0.485, y0 + bh / 2, f"block {b}", ha="center", va="center",
                fontsize=7.5)
    ax.text(x0 + 2 * bw, y0 + bh + 0.21, "thread 0: blocks [at[0], at[1])", ha="center",
            fontsize=8.5, fontweight="bold", color="#1f4e79")
    ax.text(x0 + 6 * bw, y0 + bh + 0.21, "thread 1: blocks [at[1], at[2])", ha="center",
            fontsize=8.5, fontweight="bold", color="#843c0c")
    xs = x0 + split * bw - 0.0018
    ax.plot([xs, xs], [y0 - 0.06, y0 + bh + 0.18], color="k", lw=1.4, ls="--")
    ax.text(xs + 0.01, y0 + bh + 0.09, "at[1] moves with the\nmeasured block times",
            ha="left", fontsize=7.2)
    # An in-block pair in block 1, a cross-block pair from block 2 (owner) to block 5 (partner).
    a, c = x0 + 1.25 * bw, x0 + 1.7 * bw
    arrow(ax, (a, y0 + bh), (c, y0 + bh), style="<|-|>", rad=-0.9, colour="#1f4e79")
    ax.text((a + c) / 2, y0 + bh + 0.105, "in-block pair:\nforce to both", ha="center",
            fontsize=7, color="#1f4e79")
    o, p = x0 + 2.5 * bw, x0 + 5.45 * bw
    ax.plot([o], [y0 + 0.03], "ko", ms=3)
    ax.plot([p], [y0 + 0.03], "ko", ms=3)
    arrow(ax, (o, y0), (p - 0.005, y0 - 0.20), rad=0.12, colour="#7f1f1f", lw=1.1)
    hx, hy, hw, hh = p - 0.07, y0 - 0.36, 0.20, 0.13
    ax.add_patch(Rectangle((hx, hy), hw, hh, facecolor="#f2dcdb", edgecolor="#7f1f1f"))
    ax.text(hx + hw / 2, hy + hh / 2, "halo record of the pair\nf, t, stamp: 1 cache line",
            ha="center", va="center", fontsize=7)
    ax.text(x0 + 3.3 * bw, y0 - 0.42, "cross-block pair: the owner (lower id) adds f to itself\n"
            "and writes the partner's share to its halo slot;\n"
            "streaming stores when another thread reads it next", ha="center",
            fontsize=7, color="#7f1f1f")
    arrow(ax, (hx + hw * 0.8, hy + hh), (p + 0.01, y0), rad=-0.3, colour="#7f1f1f", ls="--")
    ax.text(hx + hw + 0.01, y0 - 0.13, "end-of-step pass: the partner\nsums its records "
            "of this\npass's stamp, in slot order", fontsize=7, color="#7f1f1f")
    # Data each block streams.
    ax.text(0.965, 0.62, "each block streams:\n- its near list (owner,\n  partner, history,\n"
            "  flag, halo slot)\n- hot records, 96 B:\n  x y z r v m w\n- forces (SoA)",
            fontsize=7.2, va="center", family="monospace")
    ax.set_xlim(0.0, 1.2)
    ax.set_ylim(-0.02, 1.0)
    ax.axis("off")


def main(out):
    fig = plt.figure(figsize=(11.0, 7.6))
    interval(fig.add_axes([0.02, 0.40, 0.96, 0.58]))
    blocks(fig.add_axes([0.02, 0.01, 0.96, 0.37]))
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
