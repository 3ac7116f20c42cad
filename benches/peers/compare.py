"""Reads the outputs of pysph_dam_break.sh (PySPH's and Talus's 2D water dam breaks, each pair
run at once, one thread each) and reports their cost to the same answer: for each code its
CPU time, steps, particles and particle-steps per CPU second, and
- `martin_moyce` (OUT/martin_moyce): the surge front Z = x_front / L against
  T = t sqrt(2 g / L), against the other code's and against Martin & Moyce (1952);
- `marrone` (OUT/marrone): Marrone et al. (2011)'s geometry, the front and the four wall
  pressures against each other and against TrixiParticles' WCSPH at H/400, measured as
  `talus validate dam_break_trixi` measures Talus (src/validation/cases/dam_break.rs).
Prints a Markdown report of the cases given (default: both) and writes it to
OUT/pysph_dam_break.md.

Run with the venv's Python (it reads PySPH's output with pysph):
    benches/peers/.venv/bin/python benches/peers/compare.py out/peers [martin_moyce] [marrone]
"""

import os
import re
import sys
from pathlib import Path

import numpy as np
import pysph
from pysph.solver.utils import get_files, load

from pysph_dam_break_marrone import H as MARRONE_H, tank_spacings

G = 9.81
TALUS_L = 0.146  # the column width of scenes/dam_break_water.ron (m)
PYSPH_L = 1.0  # the column width of pysph.examples.dam_break_2d (m)
ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "scenes/data/martin_moyce_1952.csv"
# The experiment's own times up to T = 3, and a few more where it is interpolated.
EXTRA_T = [1.0, 1.5, 2.0, 2.5, 2.66, 3.0]
# Past this Z a front is at the far wall (Z = 4), as `talus study` takes it (until_z).
WALL_Z = 3.9

# Marrone's geometry (scenes/validation/dam_break_marrone.ron, pysph_dam_break_marrone.py).
MARRONE_DX = 0.015  # H / 40, both codes
TRIXI = ROOT / "scenes/validation/data/trixiparticles_dam_break_2d_wcsph_h400.csv"
# The sensors' centres above the floor and their height (m), as the reference's.
SENSORS = {"P1": 0.006, "P2": 0.030, "P3": 0.060, "P4": 0.160}
SENSOR_HEIGHT = 0.0084
# As src/validation/cases/dam_break.rs: windows of 0.1 t* from t* = 2, the mean difference
# over t* >= 2.5, the first impact's peak within t* <= 3.5, the front to t* = 2.
WINDOW, FIRST_WINDOW, COMPARED_FROM, FIRST_IMPACT_UNTIL, FRONT_UNTIL = 0.1, 2.0, 2.5, 3.5, 2.0


def cpu_time(path):
    """User + sys CPU seconds, wall seconds and peak RSS (MB) from `/usr/bin/time -f '%U %S %e %M'`."""
    user, sys_, wall, rss_kb = path.read_text().split("\n")[-2].split()
    return float(user) + float(sys_), float(wall), float(rss_kb) / 1024


def pysph_run(out):
    """PySPH's cost (steps and particle counts from its last output file) and its output files."""
    files = get_files(str(out / "pysph"))
    last = load(files[-1])
    fluid = last["arrays"]["fluid"].get_number_of_particles()
    walls = last["arrays"]["boundary"].get_number_of_particles()
    cpu, wall, rss = cpu_time(out / "pysph.time")
    run = dict(cpu=cpu, wall=wall, rss=rss, steps=int(last["solver_data"]["count"]))
    return run | dict(fluid=fluid, all=fluid + walls), files


def talus_run(out):
    """Talus's cost: steps and particle counts from its printed lines."""
    log = (out / "talus.log").read_text()
    fluid, walls, ghosts = map(int, re.search(r"\((\d+) material, (\d+) wall, (\d+) ghost", log).groups())
    steps = int(re.search(r"(\d+) steps to t =", log).group(1))
    cpu, wall, rss = cpu_time(out / "talus.time")
    return dict(cpu=cpu, wall=wall, rss=rss, steps=steps, fluid=fluid, all=fluid + walls + ghosts)


def read_csv(path):
    """A CSV file's columns by name: '#' lines are comments, the first other line the header."""
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    values = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    return dict(zip(lines[0].split(","), values.T))


def pct(a, b):
    return f"{100 * (a - b) / b:+.1f} %"


def cost_table(out, pysph_cost, talus_cost):
    """The two codes' cost, and the ratio of their CPU times."""
    lines = [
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
    return lines + [
        "",
        f"Talus CPU / PySPH CPU: **{talus_cost['cpu'] / pysph_cost['cpu']:.2f}** (per step: {per_step:.2f}).",
    ]


def martin_moyce(out):
    pysph_cost, files = pysph_run(out)
    pysph_T, pysph_Z = [], []
    for f in files:
        data = load(f)
        pysph_T.append(data["solver_data"]["t"] * np.sqrt(2 * G / PYSPH_L))
        # The wall's surface lies dx / 2 off its first layer and the column's front edge
        # dx / 2 beyond its last particle: the front from the wall is the last particle's x.
        pysph_Z.append(data["arrays"]["fluid"].get("x").max() / PYSPH_L)
    talus_cost = talus_run(out)
    runout = read_csv(out / "talus/runout.csv")
    talus_T = runout["t_s"] * np.sqrt(2 * G / TALUS_L)
    talus_Z = runout["right_front_m"] / TALUS_L  # the extreme particle + DL / 2, from the wall at x = 0
    experiment = read_csv(EXPERIMENT)
    exp_T, exp_Z = experiment["T"], experiment["Z"]
    t_end = min(pysph_T[-1], talus_T[-1])

    lines = [
        "# PySPH vs Talus: 2D water dam break, L x 2L column of 40 x 80 particles, to T = 3",
        "",
        f"PySPH {pysph.__version__} (`dam_break_2d`, WCSPH, `--dx 0.025`, mass and h following dx, "
        "no OpenMP) and Talus (`scenes/dam_break_water.ron`, `--threads 1`, "
        "`particle_spacing=0.00365`), run at once, one thread each. CPU time is user + sys "
        "from `/usr/bin/time`; particle-steps/s counts fluid particles per CPU second.",
        *cost_table(out, pysph_cost, talus_cost),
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
    return lines + [
        "",
        f"(wall): a front is past Z = {WALL_Z}, at the far wall (Z = 4), where the experiment's "
        "tank was longer; such a row compares when the surge got there, not a front in flight.",
    ]


def t_star(t):
    return np.asarray(t) * np.sqrt(G / MARRONE_H)


def window_means(t, p):
    """Means over windows of WINDOW from FIRST_WINDOW: {window index: mean}, empty windows left out."""
    k = np.floor((np.asarray(t) - FIRST_WINDOW) / WINDOW + 1e-9).astype(int)
    return {w: float(np.mean(p[k == w])) for w in np.unique(k[k >= 0])}


def pressure_metrics(t, p, ref_t, ref_p):
    """Mean |difference| / mean over t* >= COMPARED_FROM and the first impact's peak, against
    the reference, both averaged over the same windows (as dam_break.rs)."""
    run, ref = window_means(t, p), window_means(ref_t, ref_p)
    paired = [(FIRST_WINDOW + (w + 0.5) * WINDOW, run[w], ref[w]) for w in sorted(run) if w in ref]
    compared = [w for w in paired if w[0] >= COMPARED_FROM]
    difference = np.mean([abs(a - b) for _, a, b in compared]) / np.mean([b for _, _, b in compared])
    first = [w for w in paired if w[0] <= FIRST_IMPACT_UNTIL]
    run_peak, ref_peak = max(w[1] for w in first), max(w[2] for w in first)
    return difference, (run_peak - ref_peak) / ref_peak


def pysph_marrone(files, dx):
    """PySPH's front (the largest x of a fluid particle's centre from the left wall's surface)
    and its sensors: the Shepard mean of the fluid's pressure with PySPH's Wendland quintic
    at each particle's h, averaged over 5 points of each sensor on the right wall's surface."""
    wall_x = (tank_spacings(dx) + 0.5) * dx
    offsets = np.linspace(-0.5, 0.5, 5) * SENSOR_HEIGHT
    t, front, sensors = [], [], {name: [] for name in SENSORS}
    for f in files:
        data = load(f)
        fluid = data["arrays"]["fluid"]
        x, y, p, h = (fluid.get(k) for k in ("x", "y", "p", "h"))
        t.append(data["solver_data"]["t"])
        front.append(x.max() - 0.5 * dx)
        for name, centre in SENSORS.items():
            readings = []
            for dy in offsets:
                q = np.hypot(x - wall_x, y - (0.5 * dx + centre + dy)) / h
                w = np.where(q < 2.0, (1 - 0.5 * q) ** 4 * (2 * q + 1), 0.0) / h**2
                readings.append(np.sum(w * p) / np.sum(w) if np.sum(w) > 0 else 0.0)
            sensors[name].append(np.mean(readings))
    return np.array(t), np.array(front), {k: np.array(v) for k, v in sensors.items()}


def marrone(out):
    pysph_cost, files = pysph_run(out)
    talus_cost = talus_run(out)
    rho_g_h = 1000.0 * G * MARRONE_H
    ref = read_csv(TRIXI)
    pysph_t, pysph_front, pysph_p = pysph_marrone(files, MARRONE_DX)
    front = read_csv(out / "talus/front.csv")
    # The probe's front is the extreme particle + DL / 2; the reference's its centre.
    talus_t, talus_front = front["t_s"], front["right_front_m"] - 0.5 * MARRONE_DX
    talus_p = {name: read_csv(out / f"talus/{name}.csv") for name in SENSORS}

    def worst_front(t, front):
        at = ref["t_star"] <= FRONT_UNTIL
        errors = (np.interp(ref["t_star"][at], t_star(t), front) - ref["front_m"][at]) / ref["front_m"][at]
        return errors[np.argmax(np.abs(errors))]

    lines = [
        "# PySPH vs Talus: 2D water dam break in Marrone et al. (2011)'s geometry, H/40, to t* = 5",
        "",
        f"PySPH {pysph.__version__} (`dam_break_2d` set to the geometry by `pysph_dam_break_marrone.py`: "
        "WCSPH, `--dx 0.015`, c0 = 20 sqrt(g H), no OpenMP) and Talus "
        "(`scenes/validation/dam_break_marrone.ron` at H/40), run at once, one thread each, to "
        "t* = t sqrt(g / H) = 5 (PySPH's run departs at t* = 5.2 as the plunging jet falls back: "
        "see pysph_dam_break.sh), not to the validation case's 7; both against TrixiParticles' WCSPH at H/400 "
        "(`scenes/validation/data/trixiparticles_dam_break_2d_wcsph_h400.csv`). CPU time is user + sys "
        "from `/usr/bin/time`; particle-steps/s counts fluid particles per CPU second.",
        *cost_table(out, pysph_cost, talus_cost),
        "",
        "Against the reference, measured as `talus validate dam_break_trixi` measures Talus: the front "
        "(the largest x of a water particle's centre) worst to t* = 2; each wall sensor's pressure "
        "averaged over windows of 0.1 t*, its mean |difference| / mean from t* = 2.5 to 5 and its first "
        "impact's peak (t* <= 3.5). PySPH's sensors are the Shepard mean of the fluid's pressure with "
        "its own kernel (Wendland quintic, support 2h = 2.6 dx) on the right wall's surface; Talus's "
        "the PressureSensor probe's, with its kernel (r_e = 4 DL). Bands: the validation report's.",
        "",
        "| metric | band | PySPH | Talus |",
        "| --- | --- | ---: | ---: |",
        f"| front to t* = 2, worst | within 3 % | {100 * worst_front(pysph_t, pysph_front):+.2f} % "
        f"| {100 * worst_front(talus_t, talus_front):+.2f} % |",
    ]
    for name in SENSORS:
        ref_t, ref_p = ref["t_star"], ref[f"{name}_Pa"] / rho_g_h
        tp, pp = t_star(pysph_t), pysph_p[name] / rho_g_h
        tt, pt = t_star(talus_p[name]["time_s"]), talus_p[name]["pressure_Pa"] / rho_g_h
        (pd, pk), (td, tk) = pressure_metrics(tp, pp, ref_t, ref_p), pressure_metrics(tt, pt, ref_t, ref_p)
        lines += [
            f"| {name} mean \\|difference\\| / mean | within 15 % | {100 * pd:.2f} % | {100 * td:.2f} % |",
            f"| {name} first impact peak | within 25 % | {100 * pk:+.2f} % | {100 * tk:+.2f} % |",
        ]
    return lines


CASES = {"martin_moyce": martin_moyce, "marrone": marrone}


def report(out, cases):
    sections = ["\n".join(CASES[case](out / case)) + "\n" for case in cases]
    text = "\n".join(sections)
    print(text, end="")
    (out / "pysph_dam_break.md").write_text(text)


if __name__ == "__main__":
    report(Path(sys.argv[1]), sys.argv[2:] or list(CASES))
