#!/usr/bin/env bash
# bench/fe2_front.py --quick (issue 24): the front is computed and plotted. Checks that every setting of the
# quick set was run over its ensemble and has finite errors and costs, that the curves of every run are
# written, and that both plots are PNG files; not the figures themselves.
# usage: fe2_front_quick.sh REPO FE2DEM MPIEXEC
set -u
repo=$1; fe2dem=$2; mpiexec=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
/usr/bin/python3 "$repo/bench/fe2_front.py" --quick --out "$work" --fe2dem "$fe2dem" --mpiexec "$mpiexec" > "$work/log" 2>&1 ||
  fail "fe2_front.py --quick: $(tail -5 "$work/log")"
/usr/bin/python3 - "$work" <<'PY' || fail "the front is incomplete"
import csv, math, sys
d = sys.argv[1]
rows = list(csv.DictReader(l for l in open(d + "/front.csv") if not l.startswith("#")))
assert [r["setting"] for r in rows] == ["prm defaults", "affine tangent"], [r["setting"] for r in rows]
for r in rows:
    assert r["completed"] == r["seeds"] == "2", r
    for k in ("wall_mean", "dem_steps_mean", "newton_mean", "axial_bias", "axial_scatter", "lateral_error_mean",
              "volumetric_bias"):
        assert math.isfinite(float(r[k])) and float(r[k]) >= 0, (k, r[k])
assert any(r["on_front"] == "1" for r in rows)
curves = list(csv.DictReader(open(d + "/curves.csv")))
for s in ("reference", "prm defaults", "affine tangent"):
    assert sum(c["setting"] == s for c in curves) == 2 * 3, s  # 2 seeds x (initial state + 2 steps)
for png in ("front.png", "curves.png"):
    assert open(d + "/" + png, "rb").read(8) == b"\x89PNG\r\n\x1a\n", png
print("fe2_front --quick:", ", ".join(f"{r['setting']} bias {float(r['axial_bias']):.2g} in {float(r['wall_mean']):.1f} s" for r in rows))
PY
echo "fe2_front --quick: front computed and plotted"
