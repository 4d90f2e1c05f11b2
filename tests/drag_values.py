#!/usr/bin/env python3
"""The hand-computed drag values of tests/test_coupling.cpp (DragLaws.MatchHandComputedValues).

An independent transcription of the drag laws from the reference's equations, not from
include/cakeflow/laws/drag.hpp. Each law gives k, the drag coefficient per unit particle volume
[kg/(m^3 s)]: a particle of volume V_p = pi d^3 / 6 feels f = k V_p (u - V); slip = |u - V| is the
interstitial slip and Re = eps rho slip d / mu (Eq. 2.14).

  Beetstra (Eqs. 2.10-2.13, one size: the factor of Eq. 2.11 is F): f = 3 pi mu d eps F (u - V)
  Ergun (Eq. 2.31 without its extra (1 - eps), docs/physics.md): k = A (1-eps) mu / (eps d^2) +
      B rho slip / d, A = 150, B = 1.75
  Di Felice (1994): f = 1/8 C_D rho pi d^2 eps^2 slip (u - V) eps^-chi, C_D = (0.63 + 4.8/sqrt(Re))^2,
      chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)
  Gidaspow (Huilin-Gidaspow blend): (1 - phi) Ergun + phi Wen-Yu, phi = 1/2 + atan(262.5 (eps-0.8))/pi,
      Wen-Yu k = 3/4 C_D rho eps slip / d eps^-2.65, C_D = 24/Re (1 + 0.15 Re^0.687) (Re < 1000)

Usage: drag_values.py             prints the table for 250 um spheres in ethanol
       drag_values.py --check F   checks that the table in F (test_coupling.cpp) holds these values
                                  to 1e-12 relative (exit 1 otherwise); the ctest unit
                                  DragLaws.HandValuesScript runs it.
"""
import math
import re
import sys

MU, RHO, D = 1.1e-3, 789.0, 250e-6
POINTS = [(0.4, 1e-3), (0.6, 2e-2), (0.9, 0.1)]  # (eps, slip [m/s])


def reynolds(eps, slip):
    return eps * RHO * slip * D / MU  # Eq. 2.14


def beetstra(eps, slip):
    re_p, s = reynolds(eps, slip), 1.0 - eps
    f = 10.0 * s / eps**2 + eps**2 * (1.0 + 1.5 * math.sqrt(s))  # Eq. 2.13
    f += (0.413 * re_p / (24.0 * eps**2) * (1.0 / eps + 3.0 * eps * s + 8.4 * re_p**-0.343)
          / (1.0 + 10.0**(3.0 * s) * re_p**(-0.5 - 2.0 * s)))
    force_per_slip = 3.0 * math.pi * MU * D * eps * f  # Eq. 2.10
    return force_per_slip / (math.pi / 6.0 * D**3)


def ergun(eps, slip, a=150.0, b=1.75):
    return a * (1.0 - eps) * MU / (eps * D * D) + b * RHO * slip / D  # Eq. 2.31, corrected


def di_felice(eps, slip):
    re_p = reynolds(eps, slip)
    cd = (0.63 + 4.8 / math.sqrt(re_p))**2
    chi = 3.7 - 0.65 * math.exp(-(1.5 - math.log10(re_p))**2 / 2.0)
    force_per_slip = cd * RHO * math.pi * D * D * eps**2 * slip * eps**-chi / 8.0
    return force_per_slip / (math.pi / 6.0 * D**3)


def gidaspow(eps, slip):
    re_p = reynolds(eps, slip)
    cd = 24.0 / re_p * (1.0 + 0.15 * re_p**0.687) if re_p < 1000.0 else 0.44
    wen_yu = 0.75 * cd * RHO * eps * slip / D * eps**-2.65
    phi = 0.5 + math.atan(262.5 * (eps - 0.8)) / math.pi
    return (1.0 - phi) * ergun(eps, slip) + phi * wen_yu


LAWS = (beetstra, ergun, di_felice, gidaspow)


def table():
    return [[law(eps, slip) for law in LAWS] for eps, slip in POINTS]


def check(path):
    text = open(path).read()
    rows = re.findall(r"\{\s*(0\.\d+),\s*([0-9.e-]+),\s*([0-9.]+),\s*([0-9.]+),\s*([0-9.]+),"
                      r"\s*([0-9.]+)\s*\}", text)
    if len(rows) != len(POINTS):
        print(f"{path}: expected {len(POINTS)} rows of (eps, slip, 4 laws), found {len(rows)}")
        return 1
    worst, bad = 0.0, 0
    for (eps, slip), row in zip(POINTS, rows):
        if float(row[0]) != eps or float(row[1]) != slip:
            print(f"{path}: row {row[:2]} is not the point ({eps}, {slip})")
            return 1
        for law, got in zip(LAWS, row[2:]):
            ref = law(eps, slip)
            err = abs(float(got) / ref - 1.0)
            worst = max(worst, err)
            if err > 1e-12:  # the C++ test's own tolerance (round-off of pow/exp/log)
                bad += 1
                print(f"eps {eps} slip {slip} {law.__name__}: {got} in {path}, {ref!r} here")
    print(f"{3 * len(LAWS)} values checked, largest relative difference {worst:.1e}")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        sys.exit(check(sys.argv[2]))
    print("eps  slip[m/s]  Re  beetstra  ergun  di_felice  gidaspow  (k [kg/(m^3 s)])")
    for (eps, slip), row in zip(POINTS, table()):
        print(eps, slip, f"{reynolds(eps, slip):.3g}", *(repr(v) for v in row))
