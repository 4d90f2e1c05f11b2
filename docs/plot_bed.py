#!/usr/bin/env python3
"""Renders the last snapshot of a cakeflow result.h5 as a picture of the bed.

    python3 docs/plot_bed.py out/packing/result.h5 docs/img/packing_bed.png

Needs h5py and matplotlib (Debian: python3-h5py python3-matplotlib).
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, dst):
    with h5py.File(src, "r") as f:
        snap = f["snapshots"][sorted(f["snapshots"])[-1]]
        xyz = snap["position"][:] * 1e3  # mm
        r = snap["radius"][:] * 1e3
        coord = snap["coordination"][:] if "coordination" in snap else None
        t = snap.attrs["time"]
    fig = plt.figure(figsize=(6.4, 6.4), dpi=110)
    ax = fig.add_subplot(projection="3d")
    # marker area ~ (radius in points)^2 at this figure scale
    sc = ax.scatter(xyz[:, 0], xyz[:, 1], xyz[:, 2], s=(r / r.max()) ** 2 * 9, c=coord,
                    cmap="viridis", vmin=0, vmax=9, depthshade=True, linewidths=0)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.set_box_aspect((xyz[:, 0].ptp(), xyz[:, 1].ptp(), xyz[:, 2].ptp()))
    ax.view_init(elev=12, azim=-60)
    if coord is not None:
        fig.colorbar(sc, ax=ax, shrink=0.6, label="coordination number")
    ax.set_title(f"{len(xyz)} spheres, t = {t:.3f} s")
    fig.tight_layout()
    fig.savefig(dst)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
