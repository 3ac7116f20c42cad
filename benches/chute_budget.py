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
    python3 benches/chute_budget.py out/chute --first 60 --last 80

The run's resolved scene (`out/chute/scene.ron`) gives the period, the slope and the material;
`talus check` on it gives DL, r_e, n0 and lambda, so the operators are the run's own.
"""

import argparse
import math
import re
import subprocess

import numpy as np


def number(text, pattern):
    """The first number after `pattern` in `text`."""
    found = re.search(pattern + r"\s*([-+0-9.eE]+)", text)
    if not found:
        raise SystemExit(f"no {pattern!r} in the scene or in `talus check`")
    return float(found.group(1))


def run_constants(run, talus):
    """What the budget needs of the run: its scene's parameters and its lattice constants."""
    scene = open(f"{run}/scene.ron").read()
    check = subprocess.run([talus, "check", f"{run}/scene.ron"], capture_output=True, text=True, check=True).stdout
    domain = re.search(r"domain: \(\s*min: \(([^,]+), [^)]+\),\s*max: \(([^,]+),", scene)
    return dict(
        period=float(domain.group(2)) - float(domain.group(1)),
        slope=math.radians(number(scene, r"slope_deg:")),
        g=number(scene, r"gravity: \(\s*magnitude:"),
        density=number(scene, r"material: \(\s*density:"),
        solid_fraction=number(scene, r"solid_fraction:"),
        grain=number(scene, r"grain_diameter:"),
        dl=number(check, r"DL ="),
        re=number(check, r"r_e ="),
        n0=number(check, r"n0 ="),
        lam=number(check, r"lambda ="),
    )


def frame(folder, k):
    """x, y, speed, p, kind, mu, I of frame k (`talus export --frames`)."""
    a = np.loadtxt(f"{folder}/particles_{k:05d}.csv", delimiter=",", skiprows=2)
    return a[:, 0], a[:, 1], a[:, 3], a[:, 4], a[:, 5], a[:, 6], a[:, 7]


def planes(args):
    c = run_constants(args.run, args.talus)
    dl, lx, re, n0 = c["dl"], c["period"], c["re"], c["n0"]
    laplacian = 4.0 / (c["lam"] * n0)
    theta = c["slope"]
    rho, grain_density = c["density"], c["density"] / c["solid_fraction"]
    rows = {}
    for k in range(args.first, args.last + 1):
        x, y, speed, p, kind, mu, inertial = frame(f"{args.run}/frames", k)
        material = kind == 0
        shearing = material & (inertial > 0) & (p > 0)
        rate = np.where(shearing, inertial * np.sqrt(np.maximum(p, 0.0) / grain_density) / c["grain"], 0.0)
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
            shear_load, normal_load = mass_above * c["g"] * math.sin(theta), mass_above * c["g"] * math.cos(theta)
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
    parser.add_argument("run", help="the run's folder: its scene.ron, and frames/ of `talus export --frames`")
    parser.add_argument("--first", type=int, required=True, help="first frame")
    parser.add_argument("--last", type=int, required=True, help="last frame")
    parser.add_argument("--talus", default="target/release/talus", help="the talus binary")
    args = parser.parse_args()
    print("| y/H | viscous stress / weight | pressure's shear / weight | eta eps / weight | K_op | p / normal load | mu / tan theta |")
    print("|---|---|---|---|---|---|---|")
    for key, values in sorted(planes(args).items()):
        v, q, local, pn, m = np.mean(values, axis=0)
        print(f"| {key:.2f} | {v:.4f} | {q:+.4f} | {local:.4f} | {v / local:.4f} | {pn:.4f} | {m:.4f} |")


if __name__ == "__main__":
    main()
