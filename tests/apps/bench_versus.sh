#!/usr/bin/env bash
# fe2dem-bench-dem --versus-skin: two Verlet settings shear the same packing in turn in one process.
# The same setting twice must end bitwise alike; a different one must end where a plain run with that
# setting ends, over fewer Verlet rows when its skin is smaller; --growth with it is refused. Timing
# itself is not tested.
# usage: bench_versus.sh FE2DEM_BENCH_DEM
set -u
exe=$1
fail() { echo "FAIL: $*"; exit 1; }

same=$("$exe" --n 200 --steps 600 --skin 0.2 --search-skin 0.2 --versus-skin 0.2,0.2) || fail "A/A exited non-zero"
other=$("$exe" --n 200 --steps 600 --skin 0.2 --search-skin 0.2 --versus-skin 0.03,0.4) || fail "A/B exited non-zero"
plain=$("$exe" --n 200 --steps 600 --skin 0.03 --search-skin 0.4 --json) || fail "plain run exited non-zero"
python3 - "$same" "$other" "$plain" <<'PY' || exit 1
import json, sys
s, o, p = (json.loads(a) for a in sys.argv[1:])
def check(ok, what):
    if not ok:
        print("FAIL:", what, s, o, p); sys.exit(1)
check(s["slices"] == 12, "600 steps in slices of 50 make 12 slices")
check(s["sigma_xy_a"] == s["sigma_xy_b"] and s["pairs_a"] == s["pairs_b"], "the same setting twice differs")
check(round(o["sigma_xy_b"], 2) == p["sigma_xy"], f"b's sigma_xy {o['sigma_xy_b']} != the plain run's {p['sigma_xy']}")
check(o["pairs_b"] == p["n_pairs"] and o["pairs_b"] < o["pairs_a"], "a smaller Verlet skin keeps fewer rows")
check(o["sigma_xy_a"] == s["sigma_xy_a"], "a's run depends on b")
check(o["refilters_b"] > 0 and s["refilters_a"] == 0, "the small skin refilters, the single level does not")
check(o["speedup"] > 0 and o["ns_per_contact_step_b"] > 0, "positive times")
PY
out=$("$exe" --versus-skin 0.1 --growth 2 2>&1); rc=$?
[ $rc -eq 2 ] || fail "--versus-skin with --growth: exit code $rc"
echo "$out" | grep -q -- "two different comparisons" || fail "--versus-skin with --growth message: $out"
echo "bench versus OK"
