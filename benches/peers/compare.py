"""Reads the outputs of pysph_dam_break.sh (PySPH's and Talus's 2D water dam break, run at
once, one thread each) and reports their cost to the same answer: for each code its CPU
time, steps, particles, particle-steps per CPU second, and the surge front Z = x_front / L
against T = t sqrt(2 g / L), against the other code's and against Martin & Moyce (1952).
Prints a Markdown report and writes it to OUT/pysph_dam_break.md.

Run with the venv's Python (it reads PySPH's output with pysph):
    benches/peers/.venv/bin/python benches/peers/compare.py out/peers
"""

import os
import re
import sys
from pathlib import Path

import numpy as np
import pysph
from pysph.solver.utils import get_files, load

G = 9.81
TALUS_L = 0.146  # the column width of scenes/dam_break_water.ron (m)
PYSPH_L = 1.0  # the column width of pysph.examples.dam_break_2d (m)
EXPERIMENT = Path(__file__).resolve().parents[2] / "scenes/data/martin_moyce_1952.csv"
# The experiment's own times up to T = 3, and a few more where it is interpolated.
EXTRA_T = [1.0, 1.5, 2.0, 2.5, 2.66, 3.0]
# Past this Z a front is at the far wall (Z = 4), as `talus study` takes it (until_z).
WALL_Z = 3.9


def cpu_time(path):
    """User + sys CPU seconds, wall seconds and peak RSS (MB) from `/usr/bin/time -f '%U %S %e %M'`."""
    user, sys_, wall, rss_kb = path.read_text().split("\n")[-2].split()
    return float(user) + float(sys_), float(wall), float(rss_kb) / 1024


def pysph_run(out):
    """Cost and front of PySPH's run: steps and particle counts from its last output file."""
    files = get_files(str(out / "pysph"))
    T, Z = [], []
    for f in files:
        data = load(f)
        T.append(data["solver_data"]["t"] * np.sqrt(2 * G / PYSPH_L))
        # The wall's surface lies dx / 2 off its first layer and the column's front edge
        # dx / 2 beyond its last particle: the front from the wall is the last particle's x.
        Z.append(data["arrays"]["fluid"].get("x").max() / PYSPH_L)
    last = load(files[-1])
    fluid = last["arrays"]["fluid"].get_number_of_particles()
    walls = last["arrays"]["boundary"].get_number_of_particles()
    cpu, wall, rss = cpu_time(out / "pysph.time")
    run = dict(cpu=cpu, wall=wall, rss=rss, steps=int(last["solver_data"]["count"]))
    return run | dict(fluid=fluid, all=fluid + walls), np.array(T), np.array(Z)


def talus_run(out):
    """Cost and front of Talus's run: steps and particle counts from its printed lines."""
    log = (out / "talus.log").read_text()
    fluid, walls, ghosts = map(int, re.search(r"\((\d+) material, (\d+) wall, (\d+) ghost", log).groups())
    steps = int(re.search(r"(\d+) steps to t =", log).group(1))
    rows = np.loadtxt(out / "talus/runout.csv", delimiter=",", comments="#", skiprows=3, usecols=(0, 2))
    T = rows[:, 0] * np.sqrt(2 * G / TALUS_L)
    Z = rows[:, 1] / TALUS_L  # the extreme particle + DL / 2, from the wall at x = 0
    cpu, wall, rss = cpu_time(out / "talus.time")
    run = dict(cpu=cpu, wall=wall, rss=rss, steps=steps, fluid=fluid, all=fluid + walls + ghosts)
    return run, T, Z


def pct(a, b):
    return f"{100 * (a - b) / b:+.1f} %"


def report(out):
    pysph_cost, pysph_T, pysph_Z = pysph_run(out)
    talus_cost, talus_T, talus_Z = talus_run(out)
    exp_T, exp_Z = np.loadtxt(EXPERIMENT, delimiter=",", comments="#", skiprows=4, unpack=True)
    t_end = min(pysph_T[-1], talus_T[-1])

    lines = [
        "# PySPH vs Talus: 2D water dam break, L x 2L column of 40 x 80 particles, to T = 3",
        "",
        f"PySPH {pysph.__version__} (`dam_break_2d`, WCSPH, `--dx 0.025`, mass and h following dx, "
        "no OpenMP) and Talus (`scenes/dam_break_water.ron`, `--threads 1`, "
        "`particle_spacing=0.00365`), run at once, one thread each. CPU time is user + sys "
        "from `/usr/bin/time`; particle-steps/s counts fluid particles per CPU second.",
        f"Machine: {os.cpu_count()} cores, load average {float((out / 'load').read_text()):.1f} as the runs ended.",
        "",
        "| code | CPU (s) | wall (s) | steps | particles (fluid / all) | particle-steps/s | us per particle-step | peak RSS (MB) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, c in (("PySPH", pysph_cost), ("Talus", talus_cost)):
        rate = c["fluid"] * c["steps"] / c["cpu"]
        lines.append(
            f"| {name} | {c['cpu']:.1f} | {c['wall']:.1f} | {c['steps']} | {c['fluid']} / {c['all']} "
            f"| {rate:.3g} | {1e6 / rate:.2f} | {c['rss']:.0f} |"
        )
    per_step = (talus_cost["cpu"] / talus_cost["steps"]) / (pysph_cost["cpu"] / pysph_cost["steps"])
    lines += [
        "",
        f"Talus CPU / PySPH CPU: **{talus_cost['cpu'] / pysph_cost['cpu']:.2f}** "
        f"(per step: {per_step:.2f}).",
        "",
        "Surge front Z = x_front / L from the back wall against T = t sqrt(2 g / L); "
        "Martin & Moyce (1952), n^2 = 2, interpolated linearly where marked *.",
        "",
        "| T | Z PySPH | Z Talus | Talus vs PySPH | Z experiment | PySPH vs exp. | Talus vs exp. |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    times = sorted({*exp_T[exp_T <= t_end], *(t for t in EXTRA_T if t <= t_end)})
    for T in times:
        zp, zt, ze = (np.interp(T, t, z) for t, z in ((pysph_T, pysph_Z), (talus_T, talus_Z), (exp_T, exp_Z)))
        mark = "" if T in exp_T else " *"
        at_wall = " (wall)" if max(zp, zt) > WALL_Z else ""
        lines.append(
            f"| {T:.3f}{at_wall} | {zp:.3f} | {zt:.3f} | {pct(zt, zp)} | {ze:.3f}{mark} | {pct(zp, ze)} | {pct(zt, ze)} |"
        )
    lines += [
        "",
        f"(wall): a front is past Z = {WALL_Z}, at the far wall (Z = 4), where the experiment's "
        "tank was longer; such a row compares when the surge got there, not a front in flight.",
    ]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    (out / "pysph_dam_break.md").write_text(text)


if __name__ == "__main__":
    report(Path(sys.argv[1]))
