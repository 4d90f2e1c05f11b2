#!/usr/bin/env python3
"""Draws a vertical section through the bed of the last snapshot in a cakeflow result.h5: every
sphere cut by the plane y = Ly/2 appears as its true-size circle, coloured by its coordination.

    python3 docs/plot_bed.py out/packing/result.h5 docs/img/packing_bed.png

Needs h5py and matplotlib (Debian: python3-h5py python3-matplotlib).
"""
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def main(src, dst):
    with h5py.File(src, "r") as f:
        snap = f["snapshots"][sorted(f["snapshots"])[-1]]
        xyz = snap["position"][:] * 1e3  # mm
        r = snap["radius"][:] * 1e3
        coord = snap["coordination"][:] if "coordination" in snap else np.zeros(len(r))
        t = snap.attrs["time"]
    y0 = 0.5 * (xyz[:, 1].min() + xyz[:, 1].max())
    dy = np.abs(xyz[:, 1] - y0)
    cut = dy < r
    rc = np.sqrt(r[cut] ** 2 - dy[cut] ** 2)  # radius of the section circle
    fig, ax = plt.subplots(figsize=(4.2, 6.4), dpi=120)
    pc = PatchCollection([Circle((x, z), q) for x, z, q in zip(xyz[cut, 0], xyz[cut, 2], rc)],
                         cmap="viridis", linewidths=0)
    pc.set_array(coord[cut].astype(float))
    pc.set_clim(0, 9)
    ax.add_collection(pc)
    ax.set_xlim(xyz[:, 0].min() - r.max(), xyz[:, 0].max() + r.max())
    ax.set_ylim(0, xyz[:, 2].max() + 2 * r.max())
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"{len(r)} spheres poured, t = {t:.3f} s\nsection y = {y0:.2f} mm", fontsize=10)
    fig.colorbar(pc, ax=ax, shrink=0.7, label="coordination number")
    fig.tight_layout()
    fig.savefig(dst)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
