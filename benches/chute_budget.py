"""The stress budget of a periodic chute layer, plane by plane, from a run's frames.

For each plane between particle rows, from 0.1 H to 0.9 H, over the frames given:
- the viscous operator's stress across the plane: its pair terms (the MPS Laplacian, eq. 9,
  arithmetic pair mean of eta) between the material below and above, per metre of plane;
- the pressure pairs' shear across it (the `Symmetric` form, (p_i + p_j) r_ij / |r_ij|^2 w_ij);
- the weight above it, from the particles' mass (rho DL^2 each), so that no measured depth enters;
- the rheology's own stress eta |eps| = mu p, the pressure and mu of the two rows beside it.

In a steady layer the operator's stress balances the weight's shear. Where it transmits more
or less than eta |eps| (K_op != 1), or where p departs from the normal load, mu = tau / p sits
off tan theta, and Bagnold's speed with it (docs/physics.md, "Analytical solutions").

Usage (numpy required, e.g. `python3 -m venv .venv && .venv/bin/pip install numpy`):
    talus run scenes/chute_periodic.ron --out out/chute
    talus export out/chute/recording.mcap --to csv --frames --out out/chute/frames
    python3 benches/chute_budget.py out/chute/frames --spacing 0.0019333333333333333 \
        --period 0.030933333333333334 --first 60 --last 80

The defaults are those of `scenes/chute_periodic.ron` (the glass beads at 24.5 deg, r_e = 4 DL).
"""

import argparse
import math

import numpy as np


def lattice_constants(dl, re):
    """n0 and lambda of the square lattice (src/kernel.rs)."""
    reach = int(math.ceil(re / dl))
    n0 = moment = 0.0
    for i in range(-reach, reach + 1):
        for j in range(-reach, reach + 1):
            if i or j:
                r = dl * math.hypot(i, j)
                w = max(1.0 - r / re, 0.0) ** 3
                n0 += w
                moment += r * r * w
    return n0, moment / n0


def frame(folder, k):
    """x, y, speed, p, kind, mu, I of frame k (`talus export --frames`)."""
    a = np.loadtxt(f"{folder}/particles_{k:05d}.csv", delimiter=",", skiprows=2)
    return a[:, 0], a[:, 1], a[:, 3], a[:, 4], a[:, 5], a[:, 6], a[:, 7]


def planes(args):
    dl, lx = args.spacing, args.period
    re = args.support_ratio * dl
    n0, lam = lattice_constants(dl, re)
    laplacian = 4.0 / (lam * n0)
    theta = math.radians(args.slope)
    rho, grain_density = args.density, args.density / args.solid_fraction
    rows = {}
    for k in range(args.first, args.last + 1):
        x, y, speed, p, kind, mu, inertial = frame(args.frames, k)
        material = kind == 0
        shearing = material & (inertial > 0) & (p > 0)
        rate = np.where(shearing, inertial * np.sqrt(np.maximum(p, 0.0) / grain_density) / args.grain, 0.0)
        eta = np.where(rate > 0, mu * p / np.where(rate > 0, rate, 1.0), 0.0)
        u = np.where(material, speed, 0.0)
        depth = y[material].max()
        for yc in np.arange(0.1 * depth, 0.9 * depth, dl):
            below = np.where(material & (y < yc) & (y > yc - re))[0]
            above = np.where(material & (y >= yc) & (y < yc + re))[0]
            viscous = pressure = 0.0
            for i in below:
                dx = x[above] - x[i]
                dx -= lx * np.round(dx / lx)
                dy = y[above] - y[i]
                r2 = dx * dx + dy * dy
                near = r2 < re * re
                w = (1.0 - np.sqrt(r2[near]) / re) ** 3
                j = above[near]
                # Each is minus the force on the material above, the shear stress the pair
                # carries across the plane: positive where it holds the layer up the slope.
                viscous += np.sum(laplacian * 0.5 * (eta[i] + eta[j]) * (u[j] - u[i]) * w)
                pressure -= np.sum((2.0 / n0) * (p[i] + p[j]) * dx[near] / r2[near] * w)
            mass_above = rho * dl * dl * np.sum(material & (y >= yc)) / lx
            shear_load, normal_load = mass_above * 9.81 * math.sin(theta), mass_above * 9.81 * math.cos(theta)
            beside = material & (np.abs(y - yc) < dl)
            local = np.mean(eta[beside] * rate[beside])
            key = round(yc / depth, 2)
            rows.setdefault(key, []).append(
                (
                    viscous * dl * dl / lx / shear_load,
                    pressure * dl * dl / lx / shear_load,
                    local / shear_load,
                    np.mean(p[beside]) / normal_load,
                    np.mean(mu[beside]) / math.tan(theta),
                )
            )
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("frames", help="folder of `talus export --frames`")
    parser.add_argument("--spacing", type=float, default=0.0019333333333333333, help="DL (m)")
    parser.add_argument("--period", type=float, default=0.030933333333333334, help="the x period (m)")
    parser.add_argument("--first", type=int, required=True, help="first frame")
    parser.add_argument("--last", type=int, required=True, help="last frame")
    parser.add_argument("--support-ratio", type=float, default=4.0, help="r_e / DL")
    parser.add_argument("--slope", type=float, default=24.5, help="theta (deg)")
    parser.add_argument("--density", type=float, default=1500.0, help="bulk density (kg/m^3)")
    parser.add_argument("--solid-fraction", type=float, default=0.6)
    parser.add_argument("--grain", type=float, default=0.002, help="grain diameter d (m)")
    args = parser.parse_args()
    print("| y/H | viscous stress / weight | pressure's shear / weight | eta eps / weight | K_op | p / normal load | mu / tan theta |")
    print("|---|---|---|---|---|---|---|")
    for key, values in sorted(planes(args).items()):
        v, q, local, pn, m = np.mean(values, axis=0)
        print(f"| {key:.2f} | {v:.4f} | {q:+.4f} | {local:.4f} | {v / local:.4f} | {pn:.4f} | {m:.4f} |")


if __name__ == "__main__":
    main()
