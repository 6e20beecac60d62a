#!/usr/bin/env bash
# Probes of the excited strain directions only (issue 25, 3), FE2 on 2 ranks: the small case of
# fe2_case.sh on 2 x 2 elements, every side driven by u = t E x with a diagonal E (biaxial: the shear
# strain stays at round-off), modified Newton on forward probes, with `probe excitation threshold = 1e-3`
# and without. Asserted: the shear direction is not probed after the first step (2 probes a tangent
# instead of 3, counted as unexcited_probe_directions), and the stresses of every step equal those of
# the run that probes every direction within the Newton tolerance.
# usage: fe2dem_excited_probes.sh FE2DEM MPIEXEC
set -u
fe2dem=$1 mpiexec=$2
. "$(dirname "$0")/fe2_case.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
biaxial=$(all_sides "t*(-0.004*x); t*(0.002*y)")
write_fe2 excited "2, 2" "$biaxial" "    set tangent = modified newton
    set probe excitation threshold = 1e-3"
write_fe2 all "2, 2" "$biaxial" "    set tangent = modified newton"
"$mpiexec" -np 2 "$fe2dem" excited.prm > excited.log 2>&1 || fail "excited run: $(tail -3 excited.log)"
"$mpiexec" -np 2 "$fe2dem" all.prm > all.log 2>&1 || fail "all-directions run: $(tail -3 all.log)"
python3 - excited/history.csv all/history.csv <<'PY' || fail "excited probes"
import csv, sys
e = list(csv.DictReader(open(sys.argv[1])))
a = list(csv.DictReader(open(sys.argv[2])))
assert len(e) == len(a) == 5, (len(e), len(a))
total = lambda rows, k: sum(float(r[k]) for r in rows[1:])
print(f"excited probes: {total(e, 'tangent_probes'):g} probes and {total(e, 'unexcited_probe_directions'):g} "
      f"directions skipped, against {total(a, 'tangent_probes'):g} and {total(a, 'unexcited_probe_directions'):g}")
assert total(a, "unexcited_probe_directions") == 0
# step 1 probes at zero strain (nothing known: every direction); the later steps skip the shear
for r, s in zip(e[2:], a[2:]):
    assert 2 * float(s["tangent_probes"]) == 3 * float(r["tangent_probes"]), (r["step"], r["tangent_probes"], s["tangent_probes"])
    assert 2 * float(r["unexcited_probe_directions"]) == float(r["tangent_probes"]), r["step"]
largest = max(abs(float(r["stress_xx"])) for r in a)
worst = max(abs(float(x[c]) - float(y[c])) for x, y in zip(e, a) for c in ("stress_xx", "stress_yy", "stress_xy"))
print(f"excited probes: stresses off the all-directions run by {worst / largest:.2g} of the largest")
assert worst < 1e-5 * largest  # the Newton tolerance of fe2_case.sh (1e-6)
PY
echo "fe2dem_excited_probes: passed"
