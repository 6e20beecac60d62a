#!/usr/bin/env bash
# fe2dem (the macro solver) from the command line: parameter listing, clean rejections of bad input,
# the examples run, 2 ranks give the 1-rank history to solver tolerance, a step that cannot be
# completed stops with exit code 3 and the last converged state written, the .pvtu/.pvd records
# parse as XML and name files that exist.
# usage: fe2dem_macro.sh FE2DEM MPIEXEC PRM_DIR
set -u
exe=$1; mpiexec=$2; prm_dir=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
run1() { "$mpiexec" -np 1 "$exe" "$@"; }
run2() { "$mpiexec" -np 2 "$exe" "$@"; }
cd "$(dirname "$prm_dir")" || fail "no source tree"

"$exe" --print-parameters > "$work/all.prm" || fail "--print-parameters exited non-zero"
for entry in "set hole radius" "set line search steps" "set stiffness matrix" "set exact displacement" "set cutback factor"; do
  grep -q "$entry" "$work/all.prm" || fail "--print-parameters does not list '$entry'"
done
grep -q "boundary ids 0/1 at x = lower/upper" "$work/all.prm" || fail "--print-parameters lacks the documentation"

# Every shipped fe2dem case parses and validates (a renamed parameter breaks this, not a user's run).
out=$("$exe" --check "$prm_dir"/macro/*.prm "$prm_dir"/fe2/*.prm 2>&1) || fail "--check of the shipped cases: $out"
[ "$(echo "$out" | grep -c ': ok (')" -eq "$(ls "$prm_dir"/macro/*.prm "$prm_dir"/fe2/*.prm | wc -l)" ] || fail "--check: $out"
sed "s/set probe size  *= 1e-3/set probe sise = 1e-3/" "$prm_dir/fe2/biaxial_2d_small.prm" > "$work/probe_typo.prm"
out=$("$exe" --check "$prm_dir/macro/kirsch_2d.prm" "$work/probe_typo.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "--check of a typo: exit code $rc"
echo "$out" | grep -q "probe sise" || fail "--check: typo not named: $out"
echo "$out" | grep -q "kirsch_2d.prm: ok" || fail "--check: the good file not reported: $out"
# --check refuses what a run refuses before its first step (issue 28, 1): each line is a sed script
# on biaxial_2d_small.prm (or plate_hole_plastic_2d.prm after a '|') and what the message must name
B="$prm_dir/fe2/biaxial_2d_small.prm"; P="$prm_dir/macro/plate_hole_plastic_2d.prm"; C="$prm_dir/macro/compression_3d.prm"; K="$prm_dir/macro/kirsch_2d.prm"
L="$prm_dir/macro/shear_layer_second_gradient_2d.prm"
while IFS='|' read -r file script expected; do
  sed "$script" "${!file}" > "$work/hostile.prm"
  out=$("$exe" --check "$work/hostile.prm" 2>&1); rc=$?
  [ $rc -eq 1 ] || fail "--check passed '$script': exit code $rc: $out"
  echo "$out" | grep -qF "$expected" || fail "--check '$script': '$expected' not in: $out"
done <<'CASES'
B|s/time step = 4.5e-6/time step = 7e-6/|parameter 'time step' = 7e-06 s is above the critical time step estimate
P|s/set Young's modulus   = 1e9/set Young's modulus = -1e9/|invalid value -1e+09 for parameter 'Young's modulus'
P|s/set Poisson's ratio .*/set Poisson's ratio = 1e7/|'Poisson's ratio': allowed in (-1, 0.5)
B|s/set function    = -0.003\*t/set function = 1e6*t*(/|Boundary conditions (boundary id 3)/function: cannot evaluate
B|s/set function    = -0.003\*t/set function = garbage/|Boundary conditions (boundary id 3)/function: cannot evaluate
B|s/set function    = 1e5$/set function = 1e+05 m/|Boundary conditions (boundary id 0)/function: cannot evaluate
B|s/set function    = 1e5$/set function = 1e5\/(1-t)/|Boundary conditions (boundary id 0)/function: component 1 is inf at t = 1
B|s/set boundary id = 3/set boundary id = 7/|the mesh has no boundary with this id (it has 0, 1, 2, 3)
C|s/set relative tolerance = 1e-10/set relative tolerance = 0/|invalid value 0 for parameter 'Linear solver/relative tolerance': allowed in (0, 1)
K|s/set plate padding      = 1/set plate padding = 1e300/|invalid value 1e+300 for parameter 'Geometry/plate padding': allowed in (0, 20 x plate half width]
B|s/set residual tolerance     = 1e-2/set residual tolerance = 1e300/|invalid value 1e+300 for parameter 'Newton/residual tolerance': allowed below 1 (relative)
B|s/set displacement tolerance = 1e-2/set displacement tolerance = 0/|invalid value 0 for parameter 'Newton/displacement tolerance': allowed > 0 (relative)
B|s/set point       = 0, 0/set point = -inf, 0/|'Boundary conditions/Boundary 5/point': '-inf' is not a finite number
B|s/set point       = 0, 0/set point = µ, 0/|'µ' is not a number
B|s/set components  = x/set components = 1, 2/|'1' is not a component of a 2D displacement
B|s/subsection Boundary conditions/subsection Boundary conditions\n  set function constants = p0=1e+05 m/|the value of 'p0' is not a number
L|s/set second gradient penalty = 4e8/set second gradient penalty = 0/|second gradient modulus > 0 needs second gradient penalty > 0
L|s/set degree                  = 2/set degree = 1/|second gradient modulus > 0 needs degree >= 2
L|s/set yield stress factor   = .*/set yield stress factor = y - 0.5/|Material/yield stress factor: -0.
L|s/set yield stress factor   = .*/set yield stress factor = 1 +* y/|Material/yield stress factor: cannot evaluate
B|$a subsection Material\nset yield stress factor = 1..2\nend|Material/yield stress factor: cannot evaluate '1..2'
B|$a subsection Material\nsubsection DEM RVE\nset friction factor = 1 - 2*(x < 1)\nend\nend|Material/DEM RVE/friction factor = '1 - 2*(x < 1)' is -1 at (
B|$a subsection Material\nsubsection DEM RVE\nset friction factor = 1..2\nend\nend|Material/DEM RVE/friction factor: cannot evaluate '1..2'
L|$a subsection Material\nsubsection DEM RVE\nset friction factor = x +\nend\nend|Material/DEM RVE/friction factor: cannot evaluate 'x +'
B|$a subsection Boundary conditions\nsubsection Boundary 6\nset function = garbage\nend\nend|Boundary conditions/Boundary 6/function: cannot evaluate 'garbage'
CASES

out=$(run1 "$work/missing.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "missing file: exit code $rc"
echo "$out" | grep -q "cannot open the parameter file" || fail "missing file message: $out"

sed "s/set Young's modulus = 1e9/set Youngs modulus = 1e9/" "$prm_dir/macro/gmsh_square_2d.prm" > "$work/typo.prm"
out=$(run1 "$work/typo.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "typo: exit code $rc"
echo "$out" | grep -q "Youngs modulus" || fail "typo not named: $out"
echo "$out" | grep -qi "line <3[0-9]>" || fail "typo line not given: $out"

sed "s/set Poisson's ratio = 0.3/set Poisson's ratio = abc/" "$prm_dir/macro/gmsh_square_2d.prm" > "$work/type.prm"
out=$(run1 "$work/type.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "ill-typed value: exit code $rc"
echo "$out" | grep -q "Poisson's ratio" || fail "ill-typed value not named: $out"

sed "s/set Young's modulus = 1e9/set Young's modulus = -1e9/" "$prm_dir/macro/gmsh_square_2d.prm" > "$work/negative.prm"
out=$(run1 "$work/negative.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "negative modulus: exit code $rc"
echo "$out" | grep -q "Young's modulus" || fail "negative modulus not named: $out"

sed "s|prm/macro/meshes/square_2x2.msh|$work/none.msh|" "$prm_dir/macro/gmsh_square_2d.prm" > "$work/nomesh.prm"
out=$(run1 "$work/nomesh.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "missing mesh: exit code $rc"
echo "$out" | grep -q "mesh file: cannot open" || fail "missing mesh message: $out"

# The Gmsh example: uniform sigma_yy = -1 MPa, bottom reaction 2 MN.
sed "s|output/macro/gmsh_square_2d|$work/gmsh|" "$prm_dir/macro/gmsh_square_2d.prm" > "$work/gmsh.prm"
run2 "$work/gmsh.prm" > "$work/gmsh.log" 2>&1 || fail "gmsh example: $(tail -5 "$work/gmsh.log")"
python3 - "$work/gmsh/history.csv" <<'PY' || fail "gmsh example values"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
last = rows[-1]
assert abs(float(last["stress_yy"]) + 1e6) < 1e-6 * 1e6, last["stress_yy"]
assert abs(float(last["reaction_10_y"]) - 2e6) < 1e-6 * 2e6, last["reaction_10_y"]
# the internal force on the loaded top edge carries the applied pressure across it: 1 MPa on 2 m
assert abs(float(last["edge_force_12_y"]) + 2e6) < 1e-6 * 2e6, last["edge_force_12_y"]
assert abs(float(last["edge_force_12_x"])) < 1e-6 * 2e6, last["edge_force_12_x"]
PY

# A pinned vertex removes the rigid x mode of smooth platens with equal lateral pressures; its
# reaction vanishes (the pressure is balanced) and plane strain gives sigma_yy by hand:
# sigma_yy = (E eps_yy + nu (1 + nu) sigma_xx) / (1 - nu^2) = -1.14176 MPa, bottom reaction -sigma_yy w.
cat > "$work/pin.prm" <<PRM
set dimension = 2
subsection Geometry
  set type = box
  set upper corner = 0.05, 0.1
  set subdivisions = 2, 4
end
subsection Boundary conditions
  subsection Boundary 1
    set boundary id = 2
    set type = displacement
    set components = y
  end
  subsection Boundary 2
    set boundary id = 3
    set type = displacement
    set components = y
    set function = -1e-4*t
  end
  subsection Boundary 3
    set boundary id = 0
    set type = pressure
    set function = 1e5
  end
  subsection Boundary 4
    set boundary id = 1
    set type = pressure
    set function = 1e5
  end
  subsection Boundary 5
    set boundary id = 100
    set type = point displacement
    set point = 0, 0
    set components = x
  end
end
subsection Time
  set initial step = 1
end
subsection Material
  set model = linear elastic
end
subsection Output
  set folder = $work/pin
end
PRM
run2 "$work/pin.prm" > "$work/pin.log" 2>&1 || fail "pinned vertex: $(tail -3 "$work/pin.log")"
python3 - "$work/pin/history.csv" <<'PY' || fail "pinned vertex values"
import csv, sys
r = list(csv.DictReader(open(sys.argv[1])))[-1]
assert abs(float(r["reaction_100_x"])) < 1e-6, r["reaction_100_x"]
syy = (1e9 * -1e-3 + 0.3 * 1.3 * -1e5) / (1 - 0.09)
assert abs(float(r["stress_yy"]) - syy) < 1e-8 * abs(syy), (r["stress_yy"], syy)
assert abs(float(r["stress_xx"]) + 1e5) < 1e-3, r["stress_xx"]
assert abs(float(r["reaction_2_y"]) + syy * 0.05) < 1e-6 * abs(syy), r["reaction_2_y"]
# the lateral edges carry 100 kPa on their 0.1 m: +1e4 N/m on x = 0, -1e4 on x = 0.05
assert abs(float(r["edge_force_0_x"]) - 1e4) < 1e-6 * 1e4, r["edge_force_0_x"]
assert abs(float(r["edge_force_1_x"]) + 1e4) < 1e-6 * 1e4, r["edge_force_1_x"]
PY
sed 's/set point = 0, 0/set point = 0.01, 0/' "$work/pin.prm" > "$work/nopin.prm"
out=$(run1 "$work/nopin.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "point off the mesh: exit code $rc"
echo "$out" | grep -q "no mesh vertex at the point (0.01, 0)" || fail "point off the mesh message: $out"

# 1 rank and 2 ranks: the same history to solver tolerance (plasticity, line search, 5 steps).
for n in 1 2; do
  sed "s|output/macro/plate_hole_plastic_2d|$work/np$n|" "$prm_dir/macro/plate_hole_plastic_2d.prm" > "$work/np$n.prm"
  "$mpiexec" -np $n "$exe" "$work/np$n.prm" > "$work/np$n.log" 2>&1 || fail "plastic example on $n ranks: $(tail -5 "$work/np$n.log")"
done
python3 - "$work/np1/history.csv" "$work/np2/history.csv" <<'PY' || fail "1-rank and 2-rank histories differ"
import csv, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2])))
assert len(a) == len(b) == 6, (len(a), len(b))
for ra, rb in zip(a, b):
    assert ra["newton_iterations"] == rb["newton_iterations"], (ra["step"], ra["newton_iterations"], rb["newton_iterations"])
    for k in ra:
        if k in ("wall_time", "residual"):
            continue
        x, y = float(ra[k]), float(rb[k])
        family = [c for c in ra if c.split("_")[0] == k.split("_")[0]]  # reaction_*, stress_*, ...
        scale = max(abs(float(r[c])) for r in a for c in family) or 1.0
        assert abs(x - y) <= 1e-8 * scale, (ra["step"], k, x, y)
PY

# The field records: XML that names pieces which exist.
python3 - "$work/np2" <<'PY' || fail "pvd/pvtu records"
import os, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
pvd = ET.parse(os.path.join(d, "solution.pvd")).getroot()
files = [e.get("file") for e in pvd.iter("DataSet")]
assert len(files) == 6, files
for f in files:
    pvtu = ET.parse(os.path.join(d, f)).getroot()
    pieces = [p.get("Source") for p in pvtu.iter("Piece")]
    assert len(pieces) == 2, pieces
    names = [a.get("Name") for a in pvtu.iter("PDataArray")]
    for n in ("displacement", "stress_xx", "strain_xy", "equivalent_plastic_strain", "subdomain"):
        assert n in names, (n, names)
    for p in pieces:
        ET.parse(os.path.join(d, p))
PY

# scripts/shear-band reads the real 2-piece .pvtu: the plastic strain of the plate with a hole under
# tension concentrates in the ligament beside the hole, a horizontal strip through its centre.
scripts_dir=$(cd "$prm_dir/../scripts" && pwd)
last=$(ls "$work/np2"/solution-*.pvtu | tail -1)
/usr/bin/python3 "$scripts_dir/shear-band" "$last" --field equivalent_plastic_strain --json > "$work/band.json" ||
  fail "scripts/shear-band on $last"
python3 - "$work/band.json" <<'PY' || fail "shear-band on the plastic plate: $(cat "$work/band.json")"
import json, sys
b = json.load(open(sys.argv[1]))["band"]
assert min(b["angle"], 180 - b["angle"]) <= 10, b
assert abs(b["centre"][1]) < 0.25 and b["contrast"] > 2, b
PY

# A step that cannot be completed: exit code 3, the message, the converged state on disk.
sed -e "s|output/macro/plate_hole_plastic_2d|$work/stop|" -e "s/set displacement tolerance = 1e-10/set displacement tolerance = 1e-10\n  set maximum iterations = 2/" \
    "$prm_dir/macro/plate_hole_plastic_2d.prm" > "$work/stop.prm"
printf 'subsection Time\n  set maximum cutbacks = 1\nend\n' >> "$work/stop.prm"
out=$(run2 "$work/stop.prm" 2>&1); rc=$?
[ $rc -eq 3 ] || fail "unfinished step: exit code $rc ($out)"
echo "$out" | grep -q "could not be completed after 1 cutbacks" || fail "unfinished step message: $out"
[ -s "$work/stop/solution.pvd" ] && [ -s "$work/stop/history.csv" ] || fail "no output after a stopped run"
grep -qi nan "$work/stop/history.csv" && fail "NaN in history.csv"
# An empty file, and one cut off after an "end", set none of the entries that define a case (issue 28, 3):
# refused by the run and by --check, naming them; a file cut off inside a subsection is refused too.
: > "$work/empty.prm"
head -n "$(grep -n '^end' "$prm_dir/macro/kirsch_2d.prm" | head -1 | cut -d: -f1)" "$prm_dir/macro/kirsch_2d.prm" |
  grep -v "set dimension" > "$work/cut.prm"
for f in empty cut; do
  for mode in run check; do
    if [ $mode = run ]; then out=$(run1 "$work/$f.prm" 2>&1); else out=$(run1 --check "$work/$f.prm" 2>&1); fi; rc=$?
    [ $rc -eq 1 ] || fail "$f prm ($mode): exit code $rc: $out"
    echo "$out" | grep -q "does not set .*'Material/model'.*: these define the case and must be set" ||
      fail "$f prm ($mode): the missing entries not named: $out"
  done
done
head -n 12 "$prm_dir/macro/kirsch_2d.prm" > "$work/inside.prm"
grep -q "^subsection" "$work/inside.prm" && ! grep -q "^end" "$work/inside.prm" || fail "kirsch_2d.prm: line 12 is no longer inside its first subsection"
out=$(run1 "$work/inside.prm" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "unequal numbers of 'subsection' and 'end'" || fail "a file cut inside a subsection: exit code $rc: $out"
echo "fe2dem command line: all checks passed"
