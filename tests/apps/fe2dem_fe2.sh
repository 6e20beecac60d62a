#!/usr/bin/env bash
# FE2 end to end (issue "FE2 coupling"): a one-element and a 2 x 2 mesh under a homogeneous strain
# path (u = t E x on every side) reproduce fe2dem-rve on the same path, at 1 and 2 ranks, also with the
# second-gradient model (Finite element/second gradient modulus, issue 26); an RVE that
# loses its contacts cuts the macro step back, is reported, and ends the run cleanly; fe2dem-rve
# started from a checkpoint's material point continues the path as the FE2 run does.
# usage: fe2dem_fe2.sh FE2DEM FE2DEM_RVE MPIEXEC   (KEEP_WORK=DIR: work in DIR and keep it)
set -u
here=$(cd "$(dirname "$0")" && pwd)
fe2dem=$1; rve=$2; mpiexec=$3
source "$here/fe2_case.sh" # makes $work, goes there, defines fail

# fe2dem-rve on the path eps(t) = t E, E = (-0.004, 0.001; 0.001, 0.002), t = 0.25 ... 1.
printf 'exx, exy, eyx, eyy\n' > path.csv
for t in 0.25 0.5 0.75 1; do
  python3 -c "t=$t; print(-0.004*t, 0.001*t, 0.001*t, 0.002*t, sep=', ')" >> path.csv
done
write_rve rve.prm "  set program = strain path
  set strain path file = $work/path.csv"
"$rve" rve.prm > rve.log 2>&1 || fail "fe2dem-rve: $(tail -3 rve.log)"

write_fe2 one "1, 1" "$homogeneous"
write_fe2 four "2, 2" "$homogeneous"
# the second-gradient model (Q2-Q1-Q1, 9 RVEs a cell): under a homogeneous strain psi = Grad u, lambda = 0
second_gradient='set dimension = 2\nsubsection Finite element\n  set degree = 2\n  set second gradient modulus = 1\n  set second gradient penalty = 1e7\nend'
for name in one four; do
  sed -e "s|^set dimension = 2|$second_gradient|" -e "s|set folder = $work/$name|set folder = $work/sg_$name|" "$name.prm" > "sg_$name.prm"
  grep -q "second gradient modulus = 1" "sg_$name.prm" && grep -q "folder = $work/sg_$name" "sg_$name.prm" || fail "sg_$name.prm not made"
done
for run in "one 1" "four 1" "four 2" "sg_one 1" "sg_four 2"; do
  set -- $run
  "$mpiexec" -np "$2" "$fe2dem" "$1.prm" > "$1-$2.log" 2>&1 || fail "fe2dem $1 on $2 ranks: $(tail -5 "$1-$2.log")"
  grep -q "initial residual" "$1-$2.log" || fail "no initial residual reported"
  python3 - "$work/rve/rve.csv" "$work/$1/history.csv" "$1 on $2 ranks" <<'PY' || fail "FE2 and fe2dem-rve differ"
import csv, sys
rve = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
fe2 = list(csv.DictReader(open(sys.argv[2])))
assert len(rve) == 5 and len(fe2) == 5, (len(rve), len(fe2))
worst = 0.0
for a, b in zip(rve[1:], fe2[1:]):
    scale = max(abs(float(a["sigma_xx"])), abs(float(a["sigma_yy"])))
    for c in ("xx", "xy", "yy"):
        worst = max(worst, abs(float(a["sigma_" + c]) - float(b["stress_" + c])) / scale)
    assert abs(float(a["eps_xx"]) - float(b["strain_xx"])) < 1e-12
    assert float(b["points_not_converged"]) >= 0 and float(b["dem_steps"]) > 0
# The macro strain reaches the RVEs through FE gradients (round-off); the DEM path is otherwise the same
# (2e-11 to 7e-11 measured, visible since the CSVs hold round-trip digits).
assert worst < 1e-9, worst
print(sys.argv[3], "relative stress difference to fe2dem-rve:", worst)
PY
done

# With the exponential map (F = exp(eps)) on both sides the one-element run and fe2dem-rve agree as well,
# and their strains (rve.csv: log F) are the macro strains; the stresses differ from F = I + eps at second order.
sed -e "s|  set local damping = 0.1|  set local damping = 0.1\n  set cell deformation = exp(strain)|" -e "s|set folder = $work/rve|set folder = $work/rve_exp|" rve.prm > rve_exp.prm
"$rve" rve_exp.prm > rve_exp.log 2>&1 || fail "fe2dem-rve, exp(strain): $(tail -3 rve_exp.log)"
write_fe2 exp "1, 1" "$homogeneous" "    set cell deformation = exp(strain)"
"$fe2dem" exp.prm > exp.log 2>&1 || fail "fe2dem, exp(strain): $(tail -5 exp.log)"
python3 - "$work/rve_exp/rve.csv" "$work/exp/history.csv" "$work/rve/rve.csv" <<'PY' || fail "FE2 and fe2dem-rve differ with the exponential map"
import csv, sys
rows = lambda f: [r for r in csv.DictReader(l for l in open(f) if not l.startswith("#"))]
rve, fe2, linear = rows(sys.argv[1]), list(csv.DictReader(open(sys.argv[2]))), rows(sys.argv[3])
worst = second = 0.0
for a, b, c in zip(rve[1:], fe2[1:], linear[1:]):
    scale = max(abs(float(a["sigma_xx"])), abs(float(a["sigma_yy"])))
    for k in ("xx", "xy", "yy"):
        assert abs(float(a["eps_" + k]) - float(b["strain_" + k])) < 1e-12, (k, a["eps_" + k], b["strain_" + k])
        worst = max(worst, abs(float(a["sigma_" + k]) - float(b["stress_" + k])) / scale)
        second = max(second, abs(float(a["sigma_" + k]) - float(c["sigma_" + k])) / scale)
assert worst < 1e-6, worst
assert second > 0, "exp(strain) gave the stresses of I + strain"
print("exp(strain): relative stress difference FE2 to fe2dem-rve", worst, "; to I + strain", second)
PY

# fe2dem-rve started from a material point of an FE2 checkpoint (after step 2 of the one-element run)
# continues as the FE2 run and the uninterrupted fe2dem-rve run do: the same strain (total, from the
# prepared cell), the same stresses on the rest of the path.
write_fe2 cp "1, 1" "$homogeneous" "" "  set checkpoint every = 1"
sed -i 's/  set end time = 1/  set end time = 0.5/' cp.prm
"$fe2dem" cp.prm > cp.log 2>&1 || fail "fe2dem with checkpoints: $(tail -5 cp.log)"
tail -n 2 path.csv > rest.csv
sed -e "s|set strain path file = $work/path.csv|set strain path file = $work/rest.csv|" -e "s|set folder = $work/rve|set folder = $work/replay|" \
    -e "s|  set seed = 1|  set seed = 1\n  set checkpoint = $work/cp/checkpoint-00002.h5\n  set material point = 0, 3|" rve.prm > replay.prm
"$rve" replay.prm > replay.log 2>&1 || fail "fe2dem-rve from a checkpoint: $(tail -3 replay.log)"
grep -q "committed RVE of material point (cell 0, q 3)" replay.log || fail "the start is not reported: $(head -3 replay.log)"
python3 - "$work/rve/rve.csv" "$work/replay/rve.csv" <<'PY' || fail "fe2dem-rve from a checkpoint differs from the uninterrupted path"
import csv, sys
rows = lambda f: [r for r in csv.DictReader(l for l in open(f) if not l.startswith("#"))]
whole, replay = rows(sys.argv[1]), rows(sys.argv[2])
assert len(replay) == 3, len(replay)
worst = 0.0
for a, b in zip(whole[2:], replay):
    scale = max(abs(float(a["sigma_xx"])), abs(float(a["sigma_yy"])))
    for c in ("xx", "xy", "yy"):
        assert abs(float(a["eps_" + c]) - float(b["eps_" + c])) < 1e-12, (c, a["eps_" + c], b["eps_" + c])
        worst = max(worst, abs(float(a["sigma_" + c]) - float(b["sigma_" + c])) / scale)
        # rve.csv holds round-trip digits (issue 27, 4): the stresses read back bitwise the same
        assert a["sigma_" + c] == b["sigma_" + c] and float(a["sigma_" + c]).hex() == float(b["sigma_" + c]).hex(), \
            (c, a["sigma_" + c], b["sigma_" + c])
assert worst == 0.0, worst
print("fe2dem-rve from a checkpoint: relative stress difference to the uninterrupted path", worst)
PY
sed -i 's/  set material point = 0, 3/  set material point = 7, 0/' replay.prm
"$rve" replay.prm > replay-bad.log 2>&1 && fail "a material point the checkpoint lacks was accepted"
grep -q "no material point (cell 7, q 0)" replay-bad.log || fail "unclear message for a missing point: $(cat replay-bad.log)"

# One packing per point (own seeds): prepared wherever the point lives, so 1 and 2 ranks give the
# same history, and the four RVEs differ from the shared packing of the runs above.
write_fe2 own "1, 1" "$homogeneous" "    set initialisation = per point"
sed -e "s|$work/own|$work/own2|" own.prm > own2.prm
"$fe2dem" own.prm > own.log 2>&1 || fail "per point, 1 rank: $(tail -5 own.log)"
"$mpiexec" -np 2 "$fe2dem" own2.prm > own2.log 2>&1 || fail "per point, 2 ranks: $(tail -5 own2.log)"
python3 - "$work/own/history.csv" "$work/own2/history.csv" "$work/one/history.csv" <<'PY' || fail "per point initialisation"
import csv, sys
one, two, shared = (list(csv.DictReader(open(f))) for f in sys.argv[1:4])
clock = ("wall_time", "point_seconds", "rank_", "migrated")
for a, b in zip(one, two):
    for c in a:
        if not c.startswith(clock):
            assert a[c] == b[c], (a["step"], c, a[c], b[c])
assert one[0]["mean_packing_fraction"] != shared[0]["mean_packing_fraction"], "per point = one packing?"
print("per point: 1 and 2 ranks identical; mean packing fraction %s (one packing: %s)"
      % (one[0]["mean_packing_fraction"], shared[0]["mean_packing_fraction"]))
PY

# Hill-Mandel: the macro stress power, integrated by the trapezoidal rule over the steps, equals the
# volume average of the RVE boundary work int V sigma : L dt / V (DEM energy bookkeeping) to the
# quadrature error of the trapezoid over an increment (measured 1.7 % after the first step, 0.8 %
# after four).
write_fe2 hm "2, 2" "$homogeneous"
sed -i 's/      set thickness = 2e-3/      set thickness = 2e-3\n      set energy tracking = true/' hm.prm
"$mpiexec" -np 2 "$fe2dem" hm.prm > hm.log 2>&1 || fail "fe2dem Hill-Mandel run: $(tail -5 hm.log)"
python3 - "$work/hm/history.csv" <<'PY' || fail "Hill-Mandel"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
macro = 0.0
for a, b in zip(rows[:-1], rows[1:]):
    for c, m in (("xx", 1), ("yy", 1), ("xy", 2)):
        macro += m * 0.5 * (float(a["stress_" + c]) + float(b["stress_" + c])) * (float(b["strain_" + c]) - float(a["strain_" + c]))
    rve = float(b["mean_boundary_work_density"])
    assert abs(macro - rve) <= 0.03 * abs(rve), (b["step"], macro, rve)
print("Hill-Mandel: macro work %.2f J/m^3, RVE boundary work %.2f J/m^3" % (macro, rve))
PY

# 3D: one hexahedron (8 Gauss points, 6 probes each) against fe2dem-rve on the same path.
printf '# 3D path\n' > path3.csv
for t in 0.5 1; do
  python3 -c "t=$t; e=[-0.003*t, 0.0005*t, 0, 0.0005*t, 0.001*t, 0.0002*t, 0, 0.0002*t, 0.001*t]; print(*e, sep=', ')" >> path3.csv
done
sed -e 's/  set dimension = 2/  set dimension = 3/' -e 's/  set number of particles = 100/  set number of particles = 60/' \
    -e 's/  set time step = 4.5e-6/  set time step = 3e-6/' -e "s|path.csv|path3.csv|" -e "s|$work/rve|$work/rve3|" rve.prm > rve3.prm
"$rve" rve3.prm > rve3.log 2>&1 || fail "fe2dem-rve 3D: $(tail -3 rve3.log)"
homogeneous3=$(all_sides "t*(-0.003*x + 0.0005*y); t*(0.0005*x + 0.001*y + 0.0002*z); t*(0.0002*y + 0.001*z)" 6)
write_fe2 three "1, 1, 1" "$homogeneous3" "" "  set fields = true"
sed -i -e 's/^set dimension = 2/set dimension = 3/' -e 's/  set upper corner = 0.05, 0.1/  set upper corner = 0.05, 0.05, 0.1/' \
       -e 's/    set number of particles = 100/    set number of particles = 60/' -e 's/      set time step = 4.5e-6/      set time step = 3e-6/' \
       -e 's/  set initial step = 0.25/  set initial step = 0.5/' -e 's/  set maximum step = 0.25/  set maximum step = 0.5/' three.prm
"$mpiexec" -np 2 "$fe2dem" three.prm > three.log 2>&1 || fail "fe2dem 3D: $(tail -5 three.log)"
python3 - "$work/rve3/rve.csv" "$work/three/history.csv" <<'PY' || fail "3D FE2 and fe2dem-rve differ"
import csv, sys
rve = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
fe2 = list(csv.DictReader(open(sys.argv[2])))
assert len(rve) == 3 and len(fe2) == 3, (len(rve), len(fe2))
worst = 0.0
for a, b in zip(rve[1:], fe2[1:]):
    scale = max(abs(float(a["sigma_" + c + c])) for c in "xyz")
    for c in ("xx", "yy", "zz", "xy", "xz", "yz"):
        worst = max(worst, abs(float(a["sigma_" + c]) - float(b["stress_" + c])) / scale)
assert worst < 1e-6, worst
print("3D one element on 2 ranks: relative stress difference to fe2dem-rve:", worst)
PY
# scripts/cell-map on the real 3D .pvtu (2 pieces): e_max - e_min of the prescribed strain t E at t = 1
last3=$(ls "$work"/three/solution-*.pvtu | tail -1)
/usr/bin/python3 "$here/../../scripts/cell-map" "$last3" > cellmap3.txt 2>&1 || fail "cell-map on $last3: $(cat cellmap3.txt)"
/usr/bin/python3 - cellmap3.txt <<'PY' || fail "cell-map 3D: $(cat cellmap3.txt)"
import math, re, sys
lines = open(sys.argv[1]).read().splitlines()
mean = float(re.search(r"mean \(([^)]+)\)", lines[0]).group(1))
E = [[-0.003, 0.0005, 0.0], [0.0005, 0.001, 0.0002], [0.0, 0.0002, 0.001]]
# principal strains by cyclic Jacobi rotations (Golub & Van Loan, sec. 8.5), not the script's closed form
for sweep in range(20):
    for p, q in ((0, 1), (0, 2), (1, 2)):
        if abs(E[p][q]) < 1e-300:
            continue
        theta = 0.5 * math.atan2(2 * E[p][q], E[q][q] - E[p][p])
        c, s = math.cos(theta), math.sin(theta)
        J = [[float(i == j) for j in range(3)] for i in range(3)]
        J[p][p] = J[q][q] = c
        J[p][q], J[q][p] = s, -s
        EJ = [[sum(E[i][k] * J[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        E = [[sum(J[k][i] * EJ[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
principal = sorted(E[i][i] for i in range(3))
assert max(abs(E[i][j]) for i in range(3) for j in range(3) if i != j) < 1e-15, E
expected = principal[-1] - principal[0]
assert abs(mean - expected) < 1e-6 * expected, (mean, expected)
assert lines[1].startswith("x-z section at y = 0.025") and lines[2].split() == ["1.00"], lines
print("cell-map on the 3D solution: e_max - e_min", mean, "expected", expected)
PY

# Tension pulls the packing apart: the RVEs fail, the step is cut back, the failure is reported and
# the run ends with exit code 3, the last converged state on disk.
tension="
  subsection Boundary 1
    set boundary id = 2
    set type = displacement
    set components = y
  end
  subsection Boundary 2
    set boundary id = 0
    set type = displacement
    set components = x
  end
  subsection Boundary 3
    set boundary id = 3
    set type = displacement
    set components = y
    set function = 0.03*t
  end"
write_fe2 tension "1, 1" "$tension"
"$mpiexec" -np 2 "$fe2dem" tension.prm > tension.log 2>&1; rc=$?
[ $rc -eq 3 ] || fail "RVE failure: exit code $rc ($(tail -5 tension.log))"
grep -q "lost all its contacts" tension.log || fail "the RVE failure is not reported: $(grep -i fail tension.log | head -3)"
grep -q "cutting the step" tension.log || fail "no cutback after an RVE failure"
[ -s "$work/tension/history.csv" ] || fail "no history after a stopped run"
ls "$work"/tension/checkpoint-*.h5 > /dev/null 2>&1 || fail "no checkpoint of the last converged state after a stopped run"
grep -qi nan "$work/tension/history.csv" && fail "NaN in history.csv"
echo "FE2 end to end: all checks passed"
