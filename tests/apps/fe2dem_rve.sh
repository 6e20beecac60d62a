#!/usr/bin/env bash
# fe2dem-rve from the command line: parameter listing, clean rejections of bad input, a short run
# that writes its CSV. usage: fe2dem_rve.sh FE2DEM_RVE PRM_DIR
set -u
exe=$1; prm_dir=$2
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$exe" --print-parameters > "$work/all.prm" || fail "--print-parameters exited non-zero"
grep -q "set confining pressure" "$work/all.prm" || fail "--print-parameters does not list 'confining pressure'"
grep -q "normal stiffness" "$work/all.prm" || fail "--print-parameters does not list the contact law"

out=$("$exe" "$work/missing.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "missing file: exit code $rc"
echo "$out" | grep -q "cannot open the parameter file" || fail "missing file message: $out"

sed 's/set confining pressure = 1e5/set confinig pressure = 1e5/' "$prm_dir/biaxial_2d.prm" > "$work/typo.prm"
out=$("$exe" "$work/typo.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "typo: exit code $rc"
echo "$out" | grep -q "confinig pressure" || fail "typo not named: $out"
echo "$out" | grep -qi "line <" || fail "typo line not given: $out"

sed 's/set normal stiffness     = 1e5/set normal stiffness     = -1e5/' "$prm_dir/biaxial_2d.prm" > "$work/negative.prm"
out=$("$exe" "$work/negative.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "negative stiffness: exit code $rc"
echo "$out" | grep -q "normal stiffness" || fail "negative stiffness not named: $out"
# a value out of its documented range is refused where it is read, even where the program overrides it
sed 's/set density   = 2650/set density   = 2650\n  set local damping = 5/' "$prm_dir/biaxial_2d.prm" > "$work/damping.prm"
grep -q "local damping = 5" "$work/damping.prm" || fail "the local damping edit did not apply"
out=$("$exe" "$work/damping.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "local damping 5: exit code $rc"
echo "$out" | grep -q "local damping" || fail "local damping 5 not named: $out"
sed 's/set thickness = 2e-3/set thickness = 0/' "$prm_dir/biaxial_2d.prm" > "$work/thickness.prm"
grep -q "thickness = 0" "$work/thickness.prm" || fail "the thickness edit did not apply"
out=$("$exe" "$work/thickness.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "thickness 0: exit code $rc"
echo "$out" | grep -q "parameter 'thickness'" || fail "thickness 0 not named: $out"

printf 'not HDF5\n' > "$work/not.h5"
for f in "$work/missing.h5" "$work/not.h5"; do
  sed "s|^subsection Packing|subsection Packing\n  set checkpoint = $f|" "$prm_dir/biaxial_2d.prm" > "$work/checkpoint.prm"
  out=$("$exe" "$work/checkpoint.prm" 2>&1); rc=$?
  [ $rc -eq 1 ] || fail "bad checkpoint $f: exit code $rc"
  echo "$out" | grep -q "$f" || fail "bad checkpoint not named: $out"
done
sed "s|^subsection Packing|subsection Packing\n  set checkpoint = $work/not.h5\n  set file = $work/not.h5|" "$prm_dir/biaxial_2d.prm" > "$work/both.prm"
out=$("$exe" "$work/both.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "packing file and checkpoint: exit code $rc"
echo "$out" | grep -q "'file' and 'checkpoint'" || fail "packing file and checkpoint not named: $out"

sed 's/set strain rate        = 1/set strain rate        = 0/' "$prm_dir/biaxial_2d.prm" > "$work/rate.prm"
out=$("$exe" "$work/rate.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "zero strain rate: exit code $rc"
echo "$out" | grep -q "'strain rate'" || fail "zero strain rate not named: $out"

# a time step far below the critical one (a unit typo: 1e-300 made p = 1.5e295 Pa, q = inf) is refused
sed 's/set time step = 4.5e-6/set time step = 1e-300/' "$prm_dir/biaxial_2d.prm" > "$work/tiny.prm"
out=$("$exe" "$work/tiny.prm" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "parameter 'time step' = 1e-300 s is below 1e-6 times the critical time step" ||
  fail "a time step of 1e-300: exit code $rc: $out"

# an empty file sets none of the entries that define a case (issue 28, 3)
: > "$work/empty.prm"
out=$("$exe" "$work/empty.prm" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "does not set 'Contact law/law', 'Loading/program', 'Packing/dimension'" ||
  fail "an empty prm: exit code $rc: $out"

# targets that are not reached end with exit 3, said (issue 28, 7): a confinement the servo cannot
# reach, a program stopped by its step cap, a preparation that does not converge
small() { sed -e "s|output/rve/biaxial_2d|$work/$1|" -e 's/set number of particles = 400/set number of particles = 100/' \
            -e 's/set target strain      = 0.1/set target strain      = 0.01/' "$prm_dir/biaxial_2d.prm"; }
small far | sed 's/set confining pressure = 1e5/set confining pressure = 1e9/' > "$work/far.prm"
out=$("$exe" "$work/far.prm" 2>&1); rc=$?
[ $rc -eq 3 ] || fail "an unreachable confinement: exit code $rc"
echo "$out" | grep -q "the triaxial program ends 9[0-9.]* % off its stress targets ('confining pressure' = 1000000000 Pa)" ||
  fail "an unreachable confinement not said: $out"
[ -s "$work/far/rve.csv" ] || fail "an unreachable confinement: rve.csv not written"
small capped | sed 's/set strain rate        = 1/set strain rate        = 1\n  set maximum steps = 500/' > "$work/capped.prm"
out=$("$exe" "$work/capped.prm" 2>&1); rc=$?
[ $rc -eq 3 ] && echo "$out" | grep -q "stopped by 'maximum steps' = 500 after 500 of its 2223 steps" ||
  fail "a program stopped by its step cap: exit code $rc: $out"
small unprepared | sed 's/set target pressure = 1e5/set target pressure = 1e5\n  set maximum steps = 100/' > "$work/unprepared.prm"
out=$("$exe" "$work/unprepared.prm" 2>&1); rc=$?
[ $rc -eq 3 ] && echo "$out" | grep -q "the preparation did not converge" ||
  fail "an unconverged preparation: exit code $rc: $out"

sed -e "s|output/rve/biaxial_2d|$work/run|" -e 's/set number of particles = 400/set number of particles = 100/' \
    -e 's/set target strain      = 0.1/set target strain      = 0.01/' "$prm_dir/biaxial_2d.prm" > "$work/small.prm"
"$exe" "$work/small.prm" > "$work/log.txt" 2>&1 || fail "short run failed: $(cat "$work/log.txt")"
for f in rve.csv parameters.prm prepared_packing.txt; do [ -s "$work/run/$f" ] || fail "no $f"; done
grep -q "^step,time,eps_xx" "$work/run/rve.csv" || fail "rve.csv header"
rows=$(grep -c "^[0-9]" "$work/run/rve.csv")
[ "$rows" -ge 5 ] || fail "rve.csv has $rows rows"
grep -qi "nan" "$work/run/rve.csv" && fail "NaN in rve.csv"
# every row has every column of the header (rows were once cut short by a small format buffer)
awk -F, '/^step/ {n = NF} /^[0-9]/ && NF != n {bad = 1} END {exit bad || !n}' "$work/run/rve.csv" \
  || fail "rve.csv rows and header differ in their number of columns"
# volume_ratio = det F: biaxial F is diagonal, so it is (1 + eps_xx)(1 + eps_yy) on every row
awk -F, '/^step/ {for (k = 1; k <= NF; ++k) c[$k] = k}
         /^[0-9]/ {d = (1 + $c["eps_xx"]) * (1 + $c["eps_yy"]) - $c["volume_ratio"]; if (d > 1e-7 || d < -1e-7) bad = 1; ++n}
         END {exit bad || !n || !c["volume_ratio"]}' "$work/run/rve.csv" \
  || fail "volume_ratio is not det F of the biaxial cell"
sed -e "s|output/rve/strain_path_2d|$work/path|" -e 's/set number of particles = 400/set number of particles = 100/' \
    -e 's/set increments         = 10/set increments         = 3/' "$prm_dir/strain_path_2d.prm" > "$work/path.prm"
"$exe" "$work/path.prm" > "$work/path.txt" 2>&1 || fail "strain path run failed: $(cat "$work/path.txt")"
rows=$(grep -c "^[0-9]" "$work/path/rve.csv")
[ "$rows" -eq 4 ] || fail "strain path: $rows rows, expected the start and 3 increments"
# tangent.csv (issue 25): the affine and the relaxed network tangent at the start and every increment,
# the relaxed one softer; with probes, central differences that the relaxed tangent of the prepared
# (nearly elastic) packing matches within 5 %.
/usr/bin/python3 - "$work/path/tangent.csv" <<'PY' || fail "tangent.csv of the strain path"
import csv, math, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
assert [(r["increment"], r["tangent"]) for r in rows] == [(str(k), t) for k in range(4) for t in ("affine", "relaxed")], rows
assert all(math.isfinite(float(v)) for r in rows for k, v in r.items() if k.startswith("m_"))
for k in range(4):
    affine, relaxed = rows[2 * k], rows[2 * k + 1]
    assert 0 < float(relaxed["m_11"]) < float(affine["m_11"]), (affine, relaxed)
PY
cp "$work/path.prm" "$work/probed.prm"
printf 'subsection Output\n  set folder = %s\n  set tangents = network and probes\nend\n' "$work/probed" >> "$work/probed.prm"
"$exe" "$work/probed.prm" > "$work/probed.txt" 2>&1 || fail "strain path with probed tangents failed: $(cat "$work/probed.txt")"
/usr/bin/python3 - "$work/probed/tangent.csv" <<'PY' || fail "probed tangents in tangent.csv"
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
assert [r["tangent"] for r in rows[:3]] == ["affine", "relaxed", "probed"], rows[:3]
relaxed, probed = rows[1], rows[2]
for m in ("m_11", "m_22", "m_33", "m_12"):
    assert abs(float(relaxed[m]) / float(probed[m]) - 1) < 0.05, (m, relaxed[m], probed[m])
PY
sed 's/set target strain tensor = -0.01, 0.005, 0.005, 0/set target strain tensor = -0.01, 0.005, 0.005/' \
    "$work/path.prm" > "$work/path3.prm"
out=$("$exe" "$work/path3.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "3-component strain tensor: exit code $rc"
echo "$out" | grep -q "target strain tensor" || fail "3-component strain tensor not named: $out"
# a probe of size 0 is 0/0: refused, never written as nan (issue 28)
printf 'subsection Output\n  set tangent probe size = 0\nend\n' | cat "$work/path.prm" - > "$work/h0.prm"
out=$("$exe" "$work/h0.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "tangent probe size 0: exit code $rc"
echo "$out" | grep -q "invalid value 0 for parameter 'tangent probe size': allowed in (0, 0.01)" || fail "tangent probe size 0 not named: $out"
# An isotropic extension of 1 % opens every contact of a packing at 100 kPa (overlaps of about 0.2 % of
# a diameter): the increment says so, the run goes on to the end and counts such increments; a gas
# never comes to rest, so the increments are not relaxed and the run ends with exit 3 saying so.
sed 's/set target strain tensor = -0.01, 0.005, 0.005, 0/set target strain tensor = 0.01, 0, 0, 0.01/' \
    "$work/path.prm" > "$work/apart.prm"
"$exe" "$work/apart.prm" > "$work/apart.txt" 2>&1; rc=$?
[ $rc -eq 3 ] || fail "strain path that opens the packing: exit $rc: $(cat "$work/apart.txt")"
grep -q "3 of 3 increments were not relaxed to the quasi-static criteria within 'maximum relaxation steps'" \
  "$work/apart.txt" || fail "unrelaxed increments not said: $(cat "$work/apart.txt")"
grep -q "increment 3/3: .*came apart (no contacts" "$work/apart.txt" || fail "opened packing not reported: $(cat "$work/apart.txt")"
grep -q "of 3 increments ended with the packing come apart" "$work/apart.txt" || fail "increments that came apart not counted"
grep -q -- "p -0 Pa" "$work/apart.txt" && fail "a negative zero pressure printed"
# A strain path from a table, with ParaView snapshots: one CSV row per table row, the cell of the
# last snapshot is F H0 with F = I + the last strain of the table, every particle in every file.
printf 'eps_xx, eps_xy, eps_yx, eps_yy\n-0.002, 0.001, 0.001, 0.001\n-0.004, 0.002, 0.002, 0.002  # end\n' > "$work/table.csv"
sed -e "s|output/rve/strain_path_2d|$work/table|" -e 's/set number of particles = 400/set number of particles = 100/' \
    -e "s|set increments         = 10|set increments         = 10\n  set strain path file = $work/table.csv|" \
    "$prm_dir/strain_path_2d.prm" > "$work/table.prm"
printf 'subsection Output\n  set particle files every = 1\nend\n' >> "$work/table.prm"
"$exe" "$work/table.prm" > "$work/table.txt" 2>&1 || fail "strain path table run failed: $(cat "$work/table.txt")"
rows=$(grep -c "^[0-9]" "$work/table/rve.csv")
[ "$rows" -eq 3 ] || fail "strain path table: $rows rows, expected the start and 2 increments"
python3 - "$work/table" <<'PY' || fail "particle files"
import os, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
def points(path):
    root = ET.parse(path).getroot()
    piece = next(root.iter("Piece"))
    arrays = {a.get("Name"): [float(v) for v in a.text.split()] for a in root.iter("DataArray")}
    return int(piece.get("NumberOfPoints")), arrays
for series, n_expected in (("particles.pvd", 100), ("periodic_cell.pvd", 4)):
    files = [e.get("file") for e in ET.parse(os.path.join(d, series)).getroot().iter("DataSet")]
    assert len(files) == 3, files
    for f in files:
        n, arrays = points(os.path.join(d, f))
        assert n == n_expected, (f, n)
        if series == "particles.pvd":
            assert all(0.9e-3 <= r <= 1.1e-3 for r in arrays["radius"]), f
            assert len(arrays["velocity"]) == 3 * n
_, first = points(os.path.join(d, "periodic_cell-00000.vtu"))
_, last = points(os.path.join(d, "periodic_cell-00002.vtu"))
F = [[1 - 0.004, 0.002], [0.002, 1 + 0.002]]
for corner in range(4):
    x0 = first["Points"][3 * corner:3 * corner + 2]
    x1 = last["Points"][3 * corner:3 * corner + 2]
    for a in range(2):
        expected = F[a][0] * x0[0] + F[a][1] * x0[1]
        assert abs(x1[a] - expected) <= 1e-9 * max(abs(v) for v in x0), (corner, a, x1[a], expected)
PY
printf '0 0 0\n' > "$work/bad_table.csv"
sed "s|$work/table.csv|$work/bad_table.csv|" "$work/table.prm" > "$work/bad_table.prm"
out=$("$exe" "$work/bad_table.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "bad table: exit code $rc"
echo "$out" | grep -q "bad_table.csv:1: expected 4 strain components" || fail "bad table message: $out"
# Full deformation gradients (issue 27): the example's shear-then-turn table against the same table with
# the turn left out, and the rotation program in 3D against an angle of 0, each sigma = Q sigma_0 Q^T to
# 1e-9; the rotation column gives the angle; a row with det F <= 0 is refused naming the line.
root=$(cd "$prm_dir/../.." && pwd)
sed -e 's/set number of particles = 400/set number of particles = 100/' -e "s|prm/rve/shear_then_turn_2d.csv|$root/prm/rve/shear_then_turn_2d.csv|" \
    -e "s|output/rve/shear_then_turn_2d|$work/turn|" "$prm_dir/shear_then_turn_2d.prm" > "$work/turn.prm"
head -5 "$root/prm/rve/shear_then_turn_2d.csv" > "$work/held.csv"
for k in 1 2 3 4; do sed -n 5p "$root/prm/rve/shear_then_turn_2d.csv" >> "$work/held.csv"; done
sed -e "s|$root/prm/rve/shear_then_turn_2d.csv|$work/held.csv|" -e "s|$work/turn|$work/held|" "$work/turn.prm" > "$work/held.prm"
sed -e 's/set dimension           = 2/set dimension = 3/' -e 's/set program               = deformation path/set program = rotation\n  set rotation axis = 1, 2, 2\n  set increments = 2/' \
    -e 's/set thickness = 2e-3//' -e 's/set time step = 4.5e-6/set time step = 3e-6/' -e "s|$work/turn|$work/rot3|" "$work/turn.prm" > "$work/rot3.prm"
sed -e 's/set rotation axis = 1, 2, 2/set rotation axis = 1, 2, 2\n  set rotation angle = 0/' -e "s|$work/rot3|$work/rot3_0|" "$work/rot3.prm" > "$work/rot3_0.prm"
for case in turn held rot3 rot3_0; do
  "$exe" "$work/$case.prm" > "$work/$case.txt" 2>&1 || fail "$case: $(tail -3 "$work/$case.txt")"
done
python3 - "$work" <<'PY' || fail "a turned RVE does not answer the turned stress"
import csv, math, os, sys
work = sys.argv[1]
def last(name):
    rows = list(csv.DictReader(l for l in open(os.path.join(work, name, "rve.csv")) if not l.startswith("#")))
    return rows[-1]
def stress(r, dim):  # the csv holds sigma_ab for a <= b
    return [[float(r["sigma_" + "xyz"[min(i, j)] + "xyz"[max(i, j)]]) for j in range(dim)] for i in range(dim)]
def turn(k, t):  # Rodrigues: the rotation by t about the unit axis k
    K = [[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]
    KK = [[sum(K[i][m] * K[m][j] for m in range(3)) for j in range(3)] for i in range(3)]
    return [[(i == j) + math.sin(t) * K[i][j] + (1 - math.cos(t)) * KK[i][j] for j in range(3)] for i in range(3)]
angle = 40 * math.pi / 180
for turned, held, dim, axis in (("turn", "held", 2, (0, 0, 1)), ("rot3", "rot3_0", 3, (1 / 3, 2 / 3, 2 / 3))):
    a, b = last(turned), last(held)
    Q = [row[:dim] for row in turn(axis, angle)[:dim]]
    if dim == 2:  # the polar rotation: the shear's own (-gamma/2) and the turn
        assert abs(float(a["rotation"]) - float(b["rotation"]) - angle) < 1e-12, (a["rotation"], b["rotation"])
    else:
        w = [float(a["rotation_" + c]) for c in "xyz"]
        assert max(abs(w[i] - angle * axis[i]) for i in range(3)) < 1e-12, w
    s, s0 = stress(a, dim), stress(b, dim)
    expected = [[sum(Q[i][m] * s0[m][n] * Q[j][n] for m in range(dim) for n in range(dim)) for j in range(dim)] for i in range(dim)]
    error = math.sqrt(sum((s[i][j] - expected[i][j]) ** 2 for i in range(dim) for j in range(dim)))
    scale = math.sqrt(sum(v * v for row in s0 for v in row))
    assert abs(s0[0][1]) > 1e-3 * scale or dim == 3, "the sheared stress is not anisotropic"
    assert error < 1e-9 * scale, (turned, error / scale)
    print(turned, "turned by 40 degrees: |sigma - Q sigma_0 Q^T| / |sigma_0| = %.2g" % (error / scale))
PY
# a constant velocity gradient of simple shear, gamma = 10/s x 1 ms = 0.01: the polar rotation of F = I +
# gamma e_x e_y is -atan(gamma / 2), the volume kept, log V_xy = asinh(gamma / 2) / sqrt(1 + gamma^2 / 4)
sed -e 's/set program               = deformation path/set program = velocity gradient\n  set velocity gradient = 0, 10, 0, 0\n  set duration = 1e-3\n  set increments = 2/' \
    -e "s|$work/turn|$work/shear|" "$work/turn.prm" > "$work/shear.prm"
"$exe" "$work/shear.prm" > "$work/shear.txt" 2>&1 || fail "velocity gradient: $(tail -3 "$work/shear.txt")"
python3 - "$work/shear/rve.csv" <<'PY' || fail "the velocity gradient program's F is not exp(L t)"
import csv, math, sys
r = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))[-1]
assert abs(float(r["rotation"]) + math.atan(0.005)) < 1e-12, r["rotation"]
assert abs(float(r["volume_ratio"]) - 1) < 1e-12, r["volume_ratio"]
assert abs(float(r["eps_xy"]) - math.asinh(0.005) / math.sqrt(1 + 0.005 ** 2)) < 1e-12, r["eps_xy"]
PY
printf '1, 0, 0, 1\n0, 1, 1, 0\n' > "$work/flip.csv"
sed "s|$root/prm/rve/shear_then_turn_2d.csv|$work/flip.csv|" "$work/turn.prm" > "$work/flip.prm"
out=$("$exe" "$work/flip.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "det F < 0: exit code $rc"
echo "$out" | grep -q "flip.csv:2: det F = -1" || fail "det F < 0 not named: $out"
echo "fe2dem-rve command line: all checks passed"
