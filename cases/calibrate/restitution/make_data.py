#!/usr/bin/env python3
"""Writes restitution_vs_st.csv: the reference's measured curve of the effective restitution in
liquid, Eq. 3.7 e = e_dry exp(-34.8 / St) with e_dry = 0.846 (sec. 4.3.2, Fig. 4.3), over St 7-1000,
with a measurement scatter of 0.03 (0.01 below St 15, where e is near zero), seeded.

Each row is one collision of cases/calibrate/restitution/collision_without_lubrication.toml: a ZrO2
sphere of diameter d in ethanol released from rest at gap h0, or launched at v. The Stokes number of a
row (Eq. 3.1) is the one its impact velocity gives, measured by running that row once:
    python3 make_data.py build/release/bin/cakeflow
"""
import json, math, os, random, subprocess, sys, tempfile

exe = sys.argv[1] if len(sys.argv) > 1 else "build/release/bin/cakeflow"
here = os.path.dirname(os.path.abspath(__file__))
case = os.path.join(here, "collision_without_lubrication.toml")
# d [m], grid h = 3 d [m], launch speed v [m/s] (0: released), release gap h0 [m]
# Released from rest 3-5 mm above the wall (a developed approach flow) below St 50, launched above.
rows = [(200e-6, 6e-4, 0, 3e-3), (250e-6, 7.5e-4, 0, 3e-3), (333.33e-6, 1e-3, 0, 4e-3),
        (400e-6, 1.2e-3, 0, 4e-3), (500e-6, 1.5e-3, 0, 5e-3),
        (500e-6, 1.5e-3, 0.3, 0), (500e-6, 1.5e-3, 0.5, 0), (500e-6, 1.5e-3, 0.8, 0),
        (500e-6, 1.5e-3, 1.2, 0), (500e-6, 1.5e-3, 1.8, 0), (500e-6, 1.5e-3, 2.6, 0),
        (500e-6, 1.5e-3, 3.3, 0)]
rng = random.Random(20261214)
out = ["d,h,v,h0,St,e,e_err"]
with tempfile.TemporaryDirectory() as tmp:
    for i, (d, h, v, h0) in enumerate(rows):
        sets = [f"species.particle.diameter={d}", f"domain.cell_size={h}",
                f"experiment.impact_velocity={v}", f"experiment.release_height={h0}"]
        cmd = [exe, "run", case, "--out", os.path.join(tmp, str(i)), "--quiet", "--threads", "1"]
        for s in sets:
            cmd += ["--set", s]
        st = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)["stokes_number"]
        sigma = 0.01 if st < 15 else 0.03
        e = max(0.002, 0.846 * math.exp(-34.8 / st) + rng.gauss(0.0, sigma))
        out.append(f"{d:g},{h:g},{v:g},{h0:g},{st:.4g},{e:.4f},{sigma:g}")
with open(os.path.join(here, "restitution_vs_st.csv"), "w") as f:
    f.write("\n".join(out) + "\n")
print("\n".join(out))
