#!/usr/bin/env bash
# PySPH vs Talus on the 2D water dam break: a water column L x 2L of 40 x 80 particles in a
# tank 4L wide, run to T = t sqrt(2 g / L) = 3 by PySPH's own example (dam_break_2d, WCSPH;
# see pysph_dam_break_2d.py) and by Talus (scenes/dam_break_water.ron), both at once, one
# thread each. Reports each code's CPU time, steps and particle-steps/s, and the surge front
# against the other code's and against Martin & Moyce (1952), in out/peers/pysph_dam_break.md.
#
# Run from anywhere:  bash benches/peers/pysph_dam_break.sh
# TALUS=/path/to/talus uses that binary; otherwise target/release/talus, built first.
# The first run installs PySPH from PyPI into benches/peers/.venv (a few minutes: it builds
# its extensions) and lets PySPH compile the simulation's code before the timed runs.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."
venv=$here/.venv
python=$venv/bin/python
out=out/peers

if ! "$python" -c "import pysph" 2>/dev/null; then
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$python" -m pip install --quiet pysph==1.0b2 numpy==2.4.6 Cython==3.3.2 compyle==0.9.1 \
        cyarray==1.2 mako==1.4.3 pytools==2026.1.1 Beaker==1.14.1
fi

talus=${TALUS:-target/release/talus}
if [ -z "${TALUS:-}" ]; then
    cargo build --release
fi

export OMP_NUM_THREADS=1 RAYON_NUM_THREADS=1
# T = 3 is t = 3 sqrt(L / 2g): 0.677285 s for PySPH's L = 1 m, 0.258790 s for Talus's 0.146 m
# (ended a microsecond later, so that both samples reach T = 3).
pysph_case=("$python" "$here/pysph_dam_break_2d.py" --dx 0.025 --no-openmp --pfreq 100)
rm -rf "$out" && mkdir -p "$out"

# PySPH generates and compiles the simulation's code on its first run: keep that out of the timing.
"${pysph_case[@]}" --tf 1e-4 --disable-output -d "$out/pysph_compile" >"$out/pysph_compile.log" 2>&1
rm -rf "$out/pysph_compile"

timed() { /usr/bin/time -f '%U %S %e %M' -o "$out/$1.time" "${@:2}" >"$out/$1.log" 2>&1; }
timed pysph "${pysph_case[@]}" --tf 0.677286 -d "$out/pysph" &
pysph_pid=$!
timed talus "$talus" run scenes/dam_break_water.ron --until 0.258791 --threads 1 \
    --set particle_spacing=0.00365 --out "$out/talus" --force &
talus_pid=$!
wait "$pysph_pid" || { echo "PySPH failed: see $out/pysph.log" >&2; exit 1; }
wait "$talus_pid" || { echo "Talus failed: see $out/talus.log" >&2; exit 1; }
cut -d' ' -f1 /proc/loadavg >"$out/load"  # the machine's 1-minute load as the runs ended

"$python" "$here/compare.py" "$out"
