#!/usr/bin/env bash
# FE2 with finite strain (issue 27, part 3): a one-element and a 2 x 2 mesh held at u = (F(t) - I) X on
# every side, F a shear-compression and then a rigid rotation of it by 30 degrees, reproduce fe2dem-rve's
# `deformation path` program on the same F, at 1 and 2 ranks; the rotation turns the FE2 stress with
# it (sigma = Q sigma0 Q^T); the relaxed tangent (with its geometric terms) needs no probe; finite strain
# restarts to the same history, and refuses a checkpoint of the other kinematics and the exponential map
# of small strains, by name.
# usage: fe2dem_finite_strain.sh FE2DEM FE2DEM_RVE MPIEXEC   (KEEP_WORK=DIR: work in DIR and keep it)
set -u
here=$(cd "$(dirname "$0")" && pwd)
fe2dem=$1; rve=$2; mpiexec=$3
source "$here/fe2_case.sh" # makes $work, goes there, defines fail

# F(t): t <= 0.5: I + 2t (F1 - I), F1 = (0.996, 0.002; 0, 1.002); t > 0.5: Q((t - 0.5) pi/3) F1.
printf '# F_xx, F_xy, F_yx, F_yy\n' > path.csv
python3 - >> path.csv <<'PY'
import math
for t in (0.25, 0.5, 0.75, 1.0):
    if t <= 0.5:
        F = [1 - 0.008 * t, 0.004 * t, 0.0, 1 + 0.004 * t]
    else:
        a = (t - 0.5) * math.pi / 3
        c, s = math.cos(a), math.sin(a)
        F = [0.996 * c, 0.002 * c - 1.002 * s, 0.996 * s, 0.002 * s + 1.002 * c]
    print(*(repr(v) for v in F), sep=", ")
PY
write_rve rve.prm "  set program = deformation path
  set deformation path file = $work/path.csv"
"$rve" rve.prm > rve.log 2>&1 || fail "fe2dem-rve: $(tail -3 rve.log)"

finite=$(all_sides "(t<=0.5 ? -0.008*t*x + 0.004*t*y : (0.996*cos((t-0.5)*pi/3) - 1)*x + (0.002*cos((t-0.5)*pi/3) - 1.002*sin((t-0.5)*pi/3))*y); (t<=0.5 ? 0.004*t*y : 0.996*sin((t-0.5)*pi/3)*x + (0.002*sin((t-0.5)*pi/3) + 1.002*cos((t-0.5)*pi/3) - 1)*y)")
kinematics() { sed -i 's/^subsection Geometry/subsection Finite element\n  set kinematics = finite strain\nend\nsubsection Geometry/' "$1"; }
write_fe2 one "1, 1" "$finite" "" "  set checkpoint every = 1"; kinematics one.prm
write_fe2 four "2, 2" "$finite"; kinematics four.prm
for run in "one 1" "four 1" "four 2"; do
  set -- $run
  "$mpiexec" -np "$2" "$fe2dem" "$1.prm" > "$1-$2.log" 2>&1 || fail "fe2dem $1 on $2 ranks: $(tail -5 "$1-$2.log")"
  python3 - "$work/rve/rve.csv" "$work/$1/history.csv" "$1 on $2 ranks" <<'PY' || fail "finite-strain FE2 and fe2dem-rve differ"
import csv, math, sys
rve = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
fe2 = list(csv.DictReader(open(sys.argv[2])))
assert len(rve) == 5 and len(fe2) == 5, (len(rve), len(fe2))
worst = strain = 0.0
for a, b in zip(rve[1:], fe2[1:]):
    scale = max(abs(float(a["sigma_xx"])), abs(float(a["sigma_yy"])))
    for c in ("xx", "xy", "yy"):
        worst = max(worst, abs(float(a["sigma_" + c]) - float(b["stress_" + c])) / scale)
        strain = max(strain, abs(float(a["eps_" + c]) - float(b["strain_" + c])))  # both log V
    assert float(b["dem_steps"]) > 0
assert worst < 1e-9, worst
assert strain < 1e-12, strain
# t = 0.75 -> 1 is a rigid rotation by 15 degrees: the FE2 stress turns with it, up to what the RVE's
# 1000 driving steps and relaxation change in a packing not at rest (measured 3.8e-7; the DEM turns
# its state to 1e-10, micro/ tests
# Objectivity.*, and the small-strain solver would read the turn as a strain of 0.13)
s0, s1 = fe2[3], fe2[4]
q = math.pi / 12
c, s = math.cos(q), math.sin(q)
S = [[float(s0["stress_xx"]), float(s0["stress_xy"])], [float(s0["stress_xy"]), float(s0["stress_yy"])]]
Q = [[c, -s], [s, c]]
QS = [[sum(Q[i][k] * S[k][j] for k in range(2)) for j in range(2)] for i in range(2)]
turned = [[sum(QS[i][k] * Q[j][k] for k in range(2)) for j in range(2)] for i in range(2)]
scale = max(abs(S[0][0]), abs(S[1][1]))
rotation = max(abs(turned[i][j] - float(s1["stress_" + "xy"[min(i, j)] + "xy"[max(i, j)]])) / scale for i in range(2) for j in range(2))
assert rotation < 1e-5, rotation
# and the strain log V turns the same way (its invariants stay)
e0 = [[float(s0["strain_xx"]), float(s0["strain_xy"])], [float(s0["strain_xy"]), float(s0["strain_yy"])]]
QE = [[sum(Q[i][k] * e0[k][j] for k in range(2)) for j in range(2)] for i in range(2)]
e_turned = [[sum(QE[i][k] * Q[j][k] for k in range(2)) for j in range(2)] for i in range(2)]
assert max(abs(e_turned[i][j] - float(s1["strain_" + "xy"[min(i, j)] + "xy"[max(i, j)]])) for i in range(2) for j in range(2)) < 1e-12
print(sys.argv[3], ": relative stress difference to fe2dem-rve", worst, "; the 15 degree turn off Q sigma Q^T by", rotation)
PY
done

# 3D: one hexahedron (8 Gauss points, 9 probes each) on 2 ranks against fe2dem-rve: F1 = I + E, then
# F1 turned by 20 degrees about (1, 2, 2)/3.
python3 - > fe2_3d.txt <<'PY'
import math
E = [[-0.003, 0.001, 0.0], [0.0, 0.001, 0.0004], [0.0002, 0.0, 0.001]]
F1 = [[float(i == j) + E[i][j] for j in range(3)] for i in range(3)]
n = [1 / 3, 2 / 3, 2 / 3]
K = [[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]]
mul = lambda A, B: [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
KF, KKF = mul(K, F1), mul(K, mul(K, F1))
with open("path3.csv", "w") as out:
    out.write("# F row by row\n")
    for t in (0.5, 1.0):
        a = (t - 0.5) * math.pi * 2 / 9
        S, C = math.sin(a), 1 - math.cos(a)
        F = [[F1[i][j] + S * KF[i][j] + C * KKF[i][j] for j in range(3)] for i in range(3)]
        out.write(", ".join(repr(F[i][j]) for i in range(3) for j in range(3)) + "\n")
X = "xyz"
S, C = "sin((t-0.5)*pi*2/9)", "(1 - cos((t-0.5)*pi*2/9))"
rows = []
for i in range(3):
    first = " + ".join("%r*%s" % (2 * E[i][j], "t*" + X[j]) for j in range(3))
    second = " + ".join("(%r + %s*%r + %s*%r)*%s" % (F1[i][j] - (i == j), S, KF[i][j], C, KKF[i][j], X[j]) for j in range(3))
    rows.append("(t<=0.5 ? %s : %s)" % (first, second))
print("; ".join(rows))
PY
sed -e 's/  set dimension = 2/  set dimension = 3/' -e 's/  set number of particles = 100/  set number of particles = 60/' \
    -e 's/  set time step = 4.5e-6/  set time step = 3e-6/' -e "s|path.csv|path3.csv|" -e "s|$work/rve|$work/rve3|" rve.prm > rve3.prm
"$rve" rve3.prm > rve3.log 2>&1 || fail "fe2dem-rve 3D: $(tail -3 rve3.log)"
finite3=$(all_sides "$(cat fe2_3d.txt)" 6)
write_fe2 three "1, 1, 1" "$finite3"; kinematics three.prm
sed -i -e 's/^set dimension = 2/set dimension = 3/' -e 's/  set upper corner = 0.05, 0.1/  set upper corner = 0.05, 0.05, 0.1/' \
       -e 's/    set number of particles = 100/    set number of particles = 60/' -e 's/      set time step = 4.5e-6/      set time step = 3e-6/' \
       -e 's/  set initial step = 0.25/  set initial step = 0.5/' -e 's/  set maximum step = 0.25/  set maximum step = 0.5/' three.prm
"$mpiexec" -np 2 "$fe2dem" three.prm > three.log 2>&1 || fail "fe2dem 3D: $(tail -5 three.log)"
python3 - "$work/rve3/rve.csv" "$work/three/history.csv" <<'PY' || fail "3D finite-strain FE2 and fe2dem-rve differ"
import csv, sys
rve = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
fe2 = list(csv.DictReader(open(sys.argv[2])))
assert len(rve) == 3 and len(fe2) == 3, (len(rve), len(fe2))
worst = strain = 0.0
for a, b in zip(rve[1:], fe2[1:]):
    scale = max(abs(float(a["sigma_" + c + c])) for c in "xyz")
    for c in ("xx", "yy", "zz", "xy", "xz", "yz"):
        worst = max(worst, abs(float(a["sigma_" + c]) - float(b["stress_" + c])) / scale)
        strain = max(strain, abs(float(a["eps_" + c]) - float(b["strain_" + c])))
assert worst < 1e-9, worst
assert strain < 1e-12, strain
print("3D one element on 2 ranks: relative stress difference to fe2dem-rve", worst)
PY

# The relaxed network tangent with its geometric terms: no probes, the same answers.
sed -e 's/    set loading steps = 1000/    set loading steps = 1000\n    set tangent = relaxed/' -e "s|$work/four|$work/relaxed|" four.prm > relaxed.prm
"$mpiexec" -np 2 "$fe2dem" relaxed.prm > relaxed.log 2>&1 || fail "fe2dem, finite strain, relaxed tangent: $(tail -5 relaxed.log)"
python3 - "$work/rve/rve.csv" "$work/relaxed/history.csv" <<'PY' || fail "the relaxed tangent with finite strain"
import csv, sys
rve = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
fe2 = list(csv.DictReader(open(sys.argv[2])))
assert len(fe2) == 5, len(fe2)
worst = 0.0
for a, b in zip(rve[1:], fe2[1:]):
    scale = max(abs(float(a["sigma_xx"])), abs(float(a["sigma_yy"])))
    worst = max(worst, max(abs(float(a["sigma_" + c]) - float(b["stress_" + c])) / scale for c in ("xx", "xy", "yy")))
    assert float(b["tangent_probes"]) == 0 and float(b["relaxed_tangents"]) > 0, (b["tangent_probes"], b["relaxed_tangents"])
assert worst < 1e-9, worst
print("relaxed tangent, 2 x 2 on 2 ranks: no probes, relative stress difference to fe2dem-rve", worst)
PY

# A finite-strain run restarted from its step-3 checkpoint (the RVE states and their committed H) writes
# the uninterrupted run's history, every column but the clock's.
cp one/history.csv one-history.csv
sed -e "s|$work/one|$work/again|" one.prm > again.prm
mkdir -p again && cp one/checkpoint-00003.h5 again/
"$fe2dem" again.prm --restart again/checkpoint-00003.h5 > again.log 2>&1 || fail "finite-strain restart: $(tail -5 again.log)"
python3 - one-history.csv again/history.csv <<'PY' || fail "the finite-strain restart differs from the uninterrupted run"
import csv, sys
a, b = (list(csv.DictReader(open(f))) for f in sys.argv[1:3])
assert len(a) == len(b) == 5, (len(a), len(b))
clock = ("wall_time", "point_seconds", "rank_", "migrated")
for x, y in zip(a, b):
    for c in x:
        if not c.startswith(clock):
            assert x[c] == y[c], (x["step"], c, x[c], y[c])
print("finite-strain restart from step 3: history identical")
PY

# Bad combinations, named: the relaxed tangent, a checkpoint of the other kinematics.
sed 's/    set loading steps = 1000/    set loading steps = 1000\n    set cell deformation = exp(strain)/' one.prm > exp.prm
"$fe2dem" exp.prm > exp.log 2>&1 && fail "the exponential map was accepted with finite strain"
grep -q "cell deformation = exp(strain) maps a small strain" exp.log || fail "unclear message: $(tail -3 exp.log)"
sed 's/  set kinematics = finite strain/  set kinematics = small strain/' one.prm > small.prm
"$fe2dem" small.prm --restart "$(ls one/checkpoint-*.h5 | tail -1)" > small.log 2>&1 && fail "a finite-strain checkpoint was continued with small strain"
grep -q "written with the material 'dem rve (linear), finite strain'" small.log || fail "unclear message: $(tail -3 small.log)"
echo "FE2 with finite strain: all checks passed"
