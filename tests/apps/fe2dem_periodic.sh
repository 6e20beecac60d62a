#!/usr/bin/env bash
# Periodic boxes (Geometry/periodic directions): a layer periodic in x (2D; x and z in 3D), bottom held,
# top moved by (gamma H, 0[, gamma_z H]), distorted cells. The exact solution is the homogeneous simple
# shear u = gamma y: asserted to round-off (L2 error) on 1 and 2 ranks, the top reaction mu gamma L to
# 1e-9, and the same box with free sides off by far more (so the test sees the constraints). Bad input:
# an unknown direction, and a geometry without matching faces, are refused by name.
# usage: fe2dem_periodic.sh FE2DEM MPIEXEC
set -euo pipefail
fe2dem=$1 mpiexec=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail() { echo "FAIL: $*"; exit 1; }
layer() { # name dim periodic "top function" "exact" [geometry type]
  local corner="0.1, 0.05" cells="4, 2" fixed="0; 0"
  [ "$2" = 3 ] && corner="0.1, 0.05, 0.1" cells="2, 2, 2" fixed="0; 0; 0"
  cat > "$1.prm" <<PRM
set dimension = $2
subsection Geometry
  set type = ${6:-box}
  set upper corner = $corner
  set subdivisions = $cells
  set global refinements = 1
  set distortion = 0.2
  set periodic directions = $3
end
subsection Boundary conditions
  subsection Boundary 1
    set boundary id = 2
    set type = displacement
    set function = $fixed
  end
  subsection Boundary 2
    set boundary id = 3
    set type = displacement
    set function = $4
  end
end
subsection Time
  set end time = 1
  set initial step = 0.5
end
subsection Material
  set model = linear elastic
  set Young's modulus = 1e9
  set Poisson's ratio = 0.3
end
subsection Verification
  set exact displacement = $5
end
subsection Output
  set folder = $work/$1
end
PRM
}
layer p2 2 x "1e-3*t; 0" "1e-3*t*y/0.05; 0"
layer free2 2 "" "1e-3*t; 0" "1e-3*t*y/0.05; 0"
layer p3 3 "x, z" "1e-3*t; 0; 5e-4*t" "1e-3*t*y/0.05; 0; 5e-4*t*y/0.05"
"$fe2dem" p2.prm > p2.log 2>&1 || fail "2D, 1 rank: $(tail -2 p2.log)"
mv p2 p2_1
"$mpiexec" -np 2 "$fe2dem" p2.prm > p2.log 2>&1 || fail "2D, 2 ranks: $(tail -2 p2.log)"
"$mpiexec" -np 2 "$fe2dem" free2.prm > free2.log 2>&1 || fail "2D free sides: $(tail -2 free2.log)"
"$mpiexec" -np 2 "$fe2dem" p3.prm > p3.log 2>&1 || fail "3D, 2 ranks: $(tail -2 p3.log)"
python3 - <<'PY' || fail "periodic layers"
import csv
def last(folder):
    return list(csv.DictReader(open(folder + "/history.csv")))[-1]
mu = 1e9 / (2 * 1.3)
for folder, area, checks in (("p2_1", 0.1, [("reaction_3_x", 2e-2)]), ("p2", 0.1, [("reaction_3_x", 2e-2)]),
                             ("p3", 0.01, [("reaction_3_x", 2e-2), ("reaction_3_z", 1e-2)])):
    r = last(folder)
    assert float(r["error_l2"]) < 1e-15, (folder, r["error_l2"])
    for column, gamma in checks:
        expected = mu * gamma * area
        assert abs(float(r[column]) - expected) < 1e-9 * expected, (folder, column, r[column], expected)
free = last("free2")
assert float(free["error_l2"]) > 1e-7, free["error_l2"]
print("periodic layers: L2 error %s (2D, 1 rank), %s (2D, 2 ranks), %s (3D); free sides %s" %
      (last("p2_1")["error_l2"], last("p2")["error_l2"], last("p3")["error_l2"], free["error_l2"]))
PY
layer bad 2 w "1e-3*t; 0" "0; 0"
if "$fe2dem" --check bad.prm > bad.log 2>&1; then fail "an unknown direction was accepted"; fi
grep -q "Geometry/periodic directions: 'w' is not one of x, y" bad.log || fail "unnamed: $(tail -2 bad.log)"
layer plate 2 x "1e-3*t; 0" "0; 0" "plate with hole"
if "$fe2dem" --check plate.prm > plate.log 2>&1; then fail "a plate with a hole was made periodic"; fi
grep -q "only a box has the matching faces" plate.log || fail "unnamed: $(tail -2 plate.log)"
echo "fe2dem_periodic: passed"
