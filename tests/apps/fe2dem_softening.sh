#!/usr/bin/env bash
# The first-gradient softening baseline of issue 26: prm/macro/plate_hole_softening_2d.prm (von Mises
# with linear softening, plane strain, a plate with a hole pulled in y) on refinements 2, 3 and 4, 2 ranks.
# Without a regularization the softening localizes into a band as wide as the elements: asserted, the
# elastic branch of the three meshes agrees to 1 %, the post-peak load drop grows with every refinement
# (more than 3 times from 2 to 4), and the largest increment of the equivalent plastic strain over
# t = 0.75 .. 1 grows by more than 1.8 per halving of h (a band of width ~h carrying the same jump).
# usage: fe2dem_softening.sh FE2DEM MPIEXEC PRM_DIR SCRIPTS_DIR
set -euo pipefail
fe2dem=$1 mpiexec=$2 prm=$3 scripts=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail() { echo "FAIL: $*"; exit 1; }
for r in 2 3 4; do
  sed -e "s#set global refinements = 3#set global refinements = $r#" -e "s#^  set folder .*#  set folder = $work/r$r#" \
    "$prm/macro/plate_hole_softening_2d.prm" > r$r.prm
  grep -q "global refinements = $r" r$r.prm || fail "the refinement edit did not apply"
  "$mpiexec" -np 2 "$fe2dem" r$r.prm > r$r.log 2>&1 || fail "refinement $r: $(tail -3 r$r.log)"
done
/usr/bin/python3 - "$scripts" r2 r3 r4 <<'PY' || fail "mesh dependence"
import csv, sys
sys.path.insert(0, sys.argv[1])
from fe2dem_cells import Cells
drops, peaks_of_plastic_increment, first = [], [], []
for folder in sys.argv[2:]:
    h = list(csv.DictReader(open(folder + "/history.csv")))
    force = [float(r["reaction_3_y"]) for r in h]
    assert h[-1]["time"] in ("1", "1.0") or abs(float(h[-1]["time"]) - 1) < 1e-12, h[-1]["time"]
    drops.append((max(force) - force[-1]) / max(force))
    first.append(force[1])
    before = min(range(len(h)), key=lambda k: abs(float(h[k]["time"]) - 0.75))
    a = Cells("%s/solution-%05d.pvtu" % (folder, len(h) - 1)).values("equivalent_plastic_strain")
    b = Cells("%s/solution-%05d.pvtu" % (folder, before)).values("equivalent_plastic_strain")
    peaks_of_plastic_increment.append(max(x - y for x, y in zip(a, b)))
print("softening, refinements 2, 3, 4: post-peak load drop " + ", ".join("%.3g" % d for d in drops) +
      "; largest plastic strain increment over t = 0.75 .. 1 " + ", ".join("%.3g" % p for p in peaks_of_plastic_increment))
assert max(first) - min(first) < 1e-2 * max(first), first
assert drops[0] < drops[1] < drops[2] and drops[2] > 3 * drops[0], drops
p = peaks_of_plastic_increment
assert p[1] > 1.8 * p[0] and p[2] > 1.8 * p[1], p
PY
echo "fe2dem_softening: passed"
