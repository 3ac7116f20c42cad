#!/usr/bin/env bash
# PySPH vs Talus on the 2D water dam break, each pair run at once, one thread each:
# - martin_moyce: a water column L x 2L of 40 x 80 particles in a tank 4L wide, to
#   T = t sqrt(2 g / L) = 3, by PySPH's own example (dam_break_2d, WCSPH; see
#   pysph_dam_break_2d.py) and by Talus (scenes/dam_break_water.ron); the surge front against
#   the other code's and against Martin & Moyce (1952);
# - marrone: Marrone et al. (2011)'s geometry at H/40 (80 x 40 particles), to t sqrt(g / H) =
#   5, by the same example set to it (pysph_dam_break_marrone.py) and by Talus
#   (scenes/validation/dam_break_marrone.ron); the front and the four wall pressures against
#   TrixiParticles' WCSPH at H/400.
# Reports each code's CPU time, steps and particle-steps/s, and the comparisons, in
# out/peers/pysph_dam_break.md (compare.py).
#
# Run from anywhere:  bash benches/peers/pysph_dam_break.sh [martin_moyce] [marrone]
# (default: both). TALUS=/path/to/talus uses that binary; otherwise target/release/talus,
# built first. The first run installs PySPH from PyPI into benches/peers/.venv (a few
# minutes: it builds its extensions), and PySPH compiles each simulation's code before its
# timed run.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."
venv=$here/.venv
python=$venv/bin/python
out=out/peers
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(martin_moyce marrone)
for case in "${cases[@]}"; do
    [[ $case == martin_moyce || $case == marrone ]] || { echo "unknown case $case (martin_moyce, marrone)" >&2; exit 2; }
done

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
rm -rf "$out" && mkdir -p "$out"

timed() { /usr/bin/time -f '%U %S %e %M' -o "$dir/$1.time" "${@:2}" >"$dir/$1.log" 2>&1; }

# Runs PySPH ($pysph_case, to $pysph_end s) and Talus ($talus_case) at once in $dir.
run_pair() {
    mkdir -p "$dir"
    # PySPH generates and compiles the simulation's code on its first run: keep that out of the timing.
    "${pysph_case[@]}" --tf 1e-4 --disable-output -d "$dir/pysph_compile" >"$dir/pysph_compile.log" 2>&1
    rm -rf "$dir/pysph_compile"
    timed pysph "${pysph_case[@]}" --tf "$pysph_end" -d "$dir/pysph" &
    local pysph_pid=$!
    timed talus "${talus_case[@]}" --threads 1 --out "$dir/talus" --force &
    local talus_pid=$!
    wait "$pysph_pid" || { echo "PySPH failed: see $dir/pysph.log" >&2; exit 1; }
    wait "$talus_pid" || { echo "Talus failed: see $dir/talus.log" >&2; exit 1; }
    cut -d' ' -f1 /proc/loadavg >"$dir/load"  # the machine's 1-minute load as the runs ended
}

for case in "${cases[@]}"; do
    dir=$out/$case
    case $case in
    martin_moyce)
        # T = 3 is t = 3 sqrt(L / 2g): 0.677285 s for PySPH's L = 1 m, 0.258790 s for Talus's
        # 0.146 m (ended a microsecond later, so that both samples reach T = 3).
        pysph_case=("$python" "$here/pysph_dam_break_2d.py" --dx 0.025 --no-openmp --pfreq 100)
        pysph_end=0.677286
        talus_case=("$talus" run scenes/dam_break_water.ron --until 0.258791 --set particle_spacing=0.00365)
        ;;
    marrone)
        # To t* = 5, t = 5 sqrt(H / g) = 1.236546 s, not to the scene's end at t* = 7: with its
        # defaults PySPH's run departs at t* = 5.2, as the plunging jet falls back (its dt
        # falls from 1.2e-4 s to 3e-6 s by t* = 5.6, and it dies of a segmentation fault at
        # 5.7). PySPH writes every 20 steps, about 2.3 ms, near the sensors' 0.01 t* (2.5 ms)
        # in Talus's scene: the 0.1 t* windows average about ten samples in both.
        pysph_case=("$python" "$here/pysph_dam_break_marrone.py" --dx 0.015 --no-openmp --pfreq 20)
        pysph_end=1.236547
        talus_case=("$talus" run scenes/validation/dam_break_marrone.ron --until 1.236547
            --set particle_spacing=0.015)
        ;;
    esac
    run_pair
done

"$python" "$here/compare.py" "$out" "${cases[@]}"
