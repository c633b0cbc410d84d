#!/usr/bin/env python3
"""Speed tables of a plain journal bearing's eight coefficients by short-bearing
(Ocvirk) theory, for models/cross_coupled_rotor.gear.

Source: M. I. Friswell, J. E. T. Penny, S. D. Garvey, A. W. Lees, "Dynamics of Rotating
Machines", Cambridge University Press, 2010, section 5.5.2 (short-bearing theory): the
eccentricity ratio e from the modified Sommerfeld number
    S_s = D w eta L^3 / (8 f c^2),
    e^8 - 4 e^6 + (6 - S_s^2 (16 - pi^2)) e^4 - (4 + pi^2 S_s^2) e^2 + 1 = 0,
and the dimensionless coefficients (h0 = 1 / (pi^2 (1 - e^2) + 16 e^2)^(3/2))
    a_uu = 4 h0 (pi^2 (2 - e^2) + 16 e^2)
    a_uv = h0 pi (pi^2 (1 - e^2)^2 - 16 e^4) / (e sqrt(1 - e^2))
    a_vu = -h0 pi (pi^2 (1 - e^2) (1 + 2 e^2) + 32 e^2 (1 + e^2)) / (e sqrt(1 - e^2))
    a_vv = 4 h0 (pi^2 (1 + 2 e^2) + 32 e^2 (1 + e^2) / (1 - e^2))
    b_uu = 2 pi h0 sqrt(1 - e^2) (pi^2 (1 + 2 e^2) - 16 e^2) / e
    b_uv = b_vu = -8 h0 (pi^2 (1 + 2 e^2) - 16 e^2)
    b_vv = 2 pi h0 (pi^2 (1 - e^2)^2 + 48 e^2) / (e sqrt(1 - e^2))
with K = (f / c) a and C = (f / (c w)) b; u horizontal (the model's x), v along the
static load (the model's y). Run it to print the tables the model holds.
"""
import math

# Bearing: journal diameter D, land length L, radial clearance c, oil viscosity eta,
# static load f per bearing (half the rotor's weight).
D = 0.05
L = 0.02
c = 90e-6
eta = 0.015
f = 0.5 * 9.81 * 30.0   # the model's rotor (shaft and disk) weighs about 30 kg

SPEEDS_RPM = [500, 1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000, 10000]


def eccentricity(s):
    """The root in (0, 1) of the quartic in e^2 (bisection: the left side falls from 1)."""
    def p(x):
        return x**4 - 4 * x**3 + (6 - s * s * (16 - math.pi**2)) * x**2 - (4 + math.pi**2 * s * s) * x + 1
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if p(mid) > 0:
            lo = mid
        else:
            hi = mid
    return math.sqrt(0.5 * (lo + hi))


def coefficients(rpm):
    w = rpm * math.pi / 30
    s = D * w * eta * L**3 / (8 * f * c * c)
    e = eccentricity(s)
    pi2 = math.pi**2
    h0 = 1 / (pi2 * (1 - e * e) + 16 * e * e) ** 1.5
    r = math.sqrt(1 - e * e)
    a = {
        "kx": 4 * h0 * (pi2 * (2 - e * e) + 16 * e * e),
        "kxy": h0 * math.pi * (pi2 * (1 - e * e) ** 2 - 16 * e**4) / (e * r),
        "kyx": -h0 * math.pi * (pi2 * (1 - e * e) * (1 + 2 * e * e) + 32 * e * e * (1 + e * e)) / (e * r),
        "ky": 4 * h0 * (pi2 * (1 + 2 * e * e) + 32 * e * e * (1 + e * e) / (1 - e * e)),
    }
    b = {
        "cx": 2 * math.pi * h0 * r * (pi2 * (1 + 2 * e * e) - 16 * e * e) / e,
        "cxy": -8 * h0 * (pi2 * (1 + 2 * e * e) - 16 * e * e),
        "cyx": -8 * h0 * (pi2 * (1 + 2 * e * e) - 16 * e * e),
        "cy": 2 * math.pi * h0 * (pi2 * (1 - e * e) ** 2 + 48 * e * e) / (e * r),
    }
    k = {n: v * f / c for n, v in a.items()}
    cc = {n: v * f / (c * w) for n, v in b.items()}
    return e, s, k, cc


def main():
    rows = [coefficients(r) for r in SPEEDS_RPM]
    print("// rpm: " + ", ".join(str(r) for r in SPEEDS_RPM))
    print("// eccentricity ratio: " + ", ".join(f"{e:.3f}" for e, _, _, _ in rows))
    speeds = ", ".join(f"{r} rpm" for r in SPEEDS_RPM)
    for name in ["kx", "ky", "kxy", "kyx"]:
        vals = ", ".join(f"{row[2][name]:.4g} N/m" for row in rows)
        print(f"  {name} = table(speed = [{speeds}],\n    value = [{vals}])")
    for name in ["cx", "cy", "cxy", "cyx"]:
        vals = ", ".join(f"{row[3][name]:.4g} N*s/m" for row in rows)
        print(f"  {name} = table(speed = [{speeds}],\n    value = [{vals}])")


if __name__ == "__main__":
    main()
