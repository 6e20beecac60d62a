#!/usr/bin/env bash
# fe2dem-bench-dem --growth: both sizes step the same path in one process. The large system must end
# where a separate --tile run of it ends (same stress), the small one must have been restarted as often
# as equal work needs, and a bad K is refused. Timing itself is not tested.
# usage: bench_growth.sh FE2DEM_BENCH_DEM
set -u
exe=$1
fail() { echo "FAIL: $*"; exit 1; }

growth=$("$exe" --n 200 --growth 2 --steps 25 --json) || fail "--growth exited non-zero"
tiled=$("$exe" --n 200 --tile 2 --steps 25 --json) || fail "--tile exited non-zero"
python3 - "$growth" "$tiled" <<'PY' || exit 1
import json, sys
g, t = (json.loads(a) for a in sys.argv[1:])
def check(ok, what):
    if not ok:
        print("FAIL:", what, g); sys.exit(1)
check(g["n_small"] == 200 and g["n_large"] == 1600 and t["n_particles"] == 1600, "sizes")
check(g["slices"] == 3, "25 steps in slices of 10 make 3 slices")
# 8 small steps per large step, 25 * 8 = 200 = 8 paths of 25 steps: 7 restarts
check(g["small_restarts"] == 7, "restarts for equal work")
check(g["sigma_xy_large"] == t["sigma_xy"], f"large sigma_xy {g['sigma_xy_large']} != tiled run {t['sigma_xy']}")
check(g["growth"] > 0 and g["ns_per_particle_step_small"] > 0, "positive times")
PY
out=$("$exe" --growth 1 2>&1); rc=$?
[ $rc -eq 2 ] || fail "--growth 1: exit code $rc"
echo "$out" | grep -q -- "--growth >= 2" || fail "--growth 1 message: $out"
echo "bench growth OK"
