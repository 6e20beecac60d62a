#!/usr/bin/env bash
# bench/fe2_front.py --quick (issue 24): the front is computed and plotted. On biaxial_2d_small (reference
# an FE2 ensemble) and on homogeneous_2d (reference fe2dem-rve on the same packings, paired errors), and the
# RVE-size study: checks that every setting of the quick set was run over its ensemble and has finite
# errors and costs, that the curves of every run are written, and that the plots are PNG files; not the
# figures themselves.
# usage: fe2_front_quick.sh REPO FE2DEM MPIEXEC FE2DEM_RVE
set -u
repo=$1; fe2dem=$2; mpiexec=$3; rve=$4
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
front() { # CASE OUT [ARGS]
  local c=$1 out=$2; shift 2
  /usr/bin/python3 "$repo/bench/fe2_front.py" --case "$c" --quick --out "$out" --fe2dem "$fe2dem" --fe2dem-rve "$rve" \
    --mpiexec "$mpiexec" "$@" > "$out.log" 2>&1 || fail "fe2_front.py --case $c --quick $*: $(tail -5 "$out.log")"
}
front biaxial_2d_small "$work/small"
front homogeneous_2d "$work/homogeneous"
front homogeneous_2d "$work/size" --rve-sizes 60,100
/usr/bin/python3 - "$work" <<'PY' || fail "a front is incomplete"
import csv, math, sys
d = sys.argv[1]
rows_of = lambda f: list(csv.DictReader(l for l in open(f) if not l.startswith("#")))
finite = lambda r, keys: all(math.isfinite(float(r[k])) and float(r[k]) >= 0 for k in keys) or (keys, r)
for case, settings, extra in (
        ("small", ["prm defaults", "affine tangent"], []),
        ("homogeneous", ["fe2dem-rve at twice the rate", "prm defaults", "affine tangent"],
         ["axial_paired", "axial_paired_ci95", "volumetric_paired"])):
    rows = rows_of(f"{d}/{case}/front.csv")
    assert [r["setting"] for r in rows] == settings, [r["setting"] for r in rows]
    for r in rows:
        assert r["completed"] == r["seeds"] == "2", r
        assert finite(r, ["wall_mean", "dem_steps_mean", "axial_bias", "axial_scatter", "lateral_error_mean",
                          "volumetric_bias"] + extra) is True, r
    fe2 = [r for r in rows if not r["setting"].startswith("fe2dem-rve")]
    assert all(math.isfinite(float(r["newton_mean"])) for r in fe2)
    assert any(r["on_front"] == "1" for r in fe2) and not any(r["on_front"] == "1" for r in rows if r not in fe2)
    curves = list(csv.DictReader(open(f"{d}/{case}/curves.csv")))
    for s in ["reference"] + settings:
        n = sum(c["setting"] == s for c in curves)
        rve_path = case == "homogeneous" and (s == "reference" or s.startswith("fe2dem-rve"))
        assert n > 2 * 3 if rve_path else n == 2 * 3, (case, s, n)  # 2 seeds x (initial state + 2 steps)
    for png in ("front.png", "curves.png"):
        assert open(f"{d}/{case}/{png}", "rb").read(8) == b"\x89PNG\r\n\x1a\n", png
    print(f"fe2_front --quick {case}:", ", ".join(f"{r['setting']} bias {float(r['axial_bias']):.2g}" for r in rows))
size = rows_of(f"{d}/size/rve_size.csv")
assert [r["n_particles"] for r in size] == ["60", "100"], size
for r in size:
    assert r["completed"] == "2" and finite(r, ["peak_mean", "peak_std", "axial_scatter"]) is True, r
assert float(size[-1]["axial_bias_vs_largest"]) == 0 and float(size[0]["axial_bias_vs_largest"]) > 0, size
assert open(f"{d}/size/rve_size.png", "rb").read(8) == b"\x89PNG\r\n\x1a\n"
PY
echo "fe2_front --quick: fronts computed and plotted"
