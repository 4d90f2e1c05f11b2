#!/usr/bin/env python3
"""The multisphere bodies in result.h5 and result.xdmf, read with h5py (issue 23 point 2).

    test_body_output.py CAKEFLOW SOURCE_DIR OUT_DIR

Runs cases/settling_clump_b.toml (in a 36 mm column) through the real binary for 20 ms (B released with its main axis
30 degrees from the horizontal) and checks /snapshots/NNNNNN/bodies of the two snapshots:
  - the datasets and their shapes (one body: position, velocity, main_axis 1 x 3, quaternion 1 x 4);
  - the quaternion is a unit one (1e-12) and the main axis is its rotation of the body x axis (1e-12);
  - the start's main axis is (cos 30, 0, sin 30) (1e-12: set by experiment.tilt);
  - d_pv and sphericity: the closed forms of two equal sub-spheres (1e-12, round-off);
  - the projected diameter at the start, the body at rest (z): Eq. 2.22 with the centres' distance
    projected on the xy plane, c cos 30 (1e-12), and the crosswise sphericity (d_pv / d_prj)^2;
  - result.xdmf has a "bodies" collection with main_axis as a Vector attribute.
Exit 77 (skipped) where h5py is missing.
"""
import math
import os
import subprocess
import sys

SKIP = 77


def main():
    try:
        import h5py
        import numpy as np
    except ImportError:
        print("h5py/numpy not available: skipped")
        return SKIP
    cakeflow, src, out = sys.argv[1:4]
    case = os.path.join(src, "cases", "settling_clump_b.toml")
    subprocess.run([cakeflow, "run", case, "--out", out, "--quiet", "--set", "time.end=0.02",
                    "--set", "experiment.tilt=30", "--set", "domain.size=[9e-3,9e-3,36e-3]",
                    "--set", "experiment.release_height=27e-3"], check=True,
                   stdout=subprocess.DEVNULL, env={k: v for k, v in dict(os.environ, OMP_NUM_THREADS="1").items()
                        if k != "CAKEFLOW_DEVICE"})  # bodies run on the host only
    r, c = 125e-6, 141e-6
    lens_v = math.pi * (4 * r + c) * (2 * r - c) ** 2 / 12
    v = 2 * 4 / 3 * math.pi * r ** 3 - lens_v
    area = 2 * (4 * math.pi * r * r - 2 * math.pi * r * (r - c / 2))
    d_pv = (6 * v / math.pi) ** (1 / 3)
    psi = math.pi ** (1 / 3) * (6 * v) ** (2 / 3) / area
    zeta = c * math.cos(math.radians(30))
    union = 2 * math.pi * r * r - (2 * r * r * math.acos(zeta / (2 * r)) - zeta * math.sqrt(4 * r * r - zeta * zeta) / 2)
    d_prj0 = math.sqrt(4 * union / math.pi)
    fails = []

    def near(name, got, want, tol):
        if not abs(got - want) <= tol * max(1.0, abs(want)):
            fails.append(f"{name}: {got!r} != {want!r} (tol {tol})")

    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        snaps = sorted(f["snapshots"].keys())
        if len(snaps) != 2:
            fails.append(f"{len(snaps)} snapshots, expected 2")
        for k, name in enumerate(snaps):
            b = f["snapshots"][name]["bodies"]
            shapes = {key: b[key].shape for key in b}
            want = {"position": (1, 3), "velocity": (1, 3), "main_axis": (1, 3), "quaternion": (1, 4),
                    "species": (1,), "volume_diameter": (1,), "sphericity": (1,),
                    "projected_diameter": (1,), "crosswise_sphericity": (1,)}
            if shapes != want:
                fails.append(f"{name}: datasets {shapes}")
                continue
            q = b["quaternion"][0]
            near(f"{name} |q|", float(np.dot(q, q)), 1.0, 1e-12)
            q0, q1, q2, q3 = q
            axis = (1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 + q0 * q3), 2 * (q1 * q3 - q0 * q2))
            for a in range(3):
                near(f"{name} main_axis[{a}]", float(b["main_axis"][0][a]), axis[a], 1e-12)
            near(f"{name} d_pv", float(b["volume_diameter"][0]), d_pv, 1e-12)
            near(f"{name} psi", float(b["sphericity"][0]), psi, 1e-12)
            if k == 0:
                start = (math.cos(math.radians(30)), 0.0, math.sin(math.radians(30)))
                for a in range(3):
                    near(f"start main_axis[{a}]", float(b["main_axis"][0][a]), start[a], 1e-12)
                near("start d_prj", float(b["projected_diameter"][0]), d_prj0, 1e-12)
                near("start crosswise psi", float(b["crosswise_sphericity"][0]), (d_pv / d_prj0) ** 2, 1e-12)
    with open(os.path.join(out, "result.xdmf")) as x:
        text = x.read()
    if 'Grid Name="bodies"' not in text or 'Attribute Name="main_axis" AttributeType="Vector"' not in text:
        fails.append("result.xdmf lacks the bodies collection with main_axis as a Vector")
    for m in fails:
        print("FAIL", m)
    print("bodies in result.h5: " + ("ok" if not fails else f"{len(fails)} failures"))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
