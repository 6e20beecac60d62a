#!/usr/bin/env bash
# Quiet points (issue 25, 3) in an FE2 run on 2 ranks: prm/fe2/homogeneous_2d.prm (one element, 100-disk
# RVEs) loaded by 1e-5 axial strain a step to t = 0.6, then unloaded, inside the contacts' elastic range
# (kappa = 500: the increment that opens or slides a contact is of the order of 1e-5 to 1e-4). With
# `skip quiet points` the steps whose increments keep the networks elastic are answered by them, without
# DEM runs or probes; the RVEs run once per step at commit. Asserted: quiet answers in most steps, no
# violation at a quiet point tolerance of 1e-3, the stress path of the run without the skip within the
# Newton tolerance, one DEM run per point in a step that follows a quiet one (no probes), and a restart
# from a quiet step writing the same history.
# usage: fe2dem_quiet_points.sh FE2DEM MPIEXEC
set -euo pipefail
fe2dem=$1 mpiexec=$2
repo=$(cd "$(dirname "$0")/../.." && pwd)
. "$repo/tests/apps/fe2_case.sh" # makes $work, goes there, defines fail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

case_prm() { # name skip
  sed -e 's#set function    = -0.003\*t#set function    = -1e-5*min(t, 1.2 - t)#' \
      -e 's#set initial step = 0.125#set initial step = 0.1#' -e 's#set maximum step = 0.125#set maximum step = 0.1#' \
      -e "s#set tangent              = modified newton#set tangent = modified newton\n    set skip quiet points = $2\n    set quiet point tolerance = 1e-3#" \
      -e "s#^  set folder .*#  set folder = $work/$1\n  set checkpoint every = 1\n  set checkpoints kept = 0#" \
      "$repo/prm/fe2/homogeneous_2d.prm" > "$1.prm"
  grep -q "skip quiet points = $2" "$1.prm" && grep -q "1e-5\*min" "$1.prm" && grep -q "checkpoint every = 1" "$1.prm" ||
    fail "the prm edits did not apply to homogeneous_2d.prm"
}
case_prm quiet true
case_prm plain false
"$mpiexec" -np 2 "$fe2dem" quiet.prm > quiet.log 2>&1 || fail "quiet run: $(tail -3 quiet.log)"
"$mpiexec" -np 2 "$fe2dem" plain.prm > plain.log 2>&1 || fail "plain run: $(tail -3 plain.log)"
python3 - quiet/history.csv plain/history.csv <<'PY' || fail "quiet points"
import csv, sys
q = list(csv.DictReader(open(sys.argv[1])))
p = list(csv.DictReader(open(sys.argv[2])))
assert len(q) == len(p) == 11, (len(q), len(p))
quiet_steps = sum(float(r["quiet_answers"]) > 0 for r in q[1:])
violations = sum(float(r["quiet_violations"]) for r in q)
steps_q = sum(float(r["dem_steps"]) for r in q)
steps_p = sum(float(r["dem_steps"]) for r in p)
probes_q = sum(float(r["tangent_probes"]) for r in q)
largest = max(abs(float(r["stress_xx"])) for r in p)
worst = max(abs(float(a["stress_xx"]) - float(b["stress_xx"])) for a, b in zip(q, p))
print(f"quiet points: {quiet_steps} of 10 steps quiet, {violations:g} violations; DEM steps {steps_q:g} against "
      f"{steps_p:g} ({steps_q / steps_p:.2f}), probes {probes_q:g}; stress_xx off the plain run by {worst / largest:.2g}")
assert quiet_steps >= 6, quiet_steps
assert violations == 0
assert sum(float(r["quiet_answers"]) for r in p) == 0
assert steps_q < 0.6 * steps_p
# a step quiet throughout whose points were quiet in the step before: one DEM run per point, at commit
settled = [r for r in q if float(r["quiet_answers"]) > 0 and float(r["tangent_probes"]) == 0]
assert len(settled) >= 5, len(settled)
assert all(float(r["point_evaluations"]) == 4 for r in settled), [r["point_evaluations"] for r in settled]
assert worst < 1e-2 * largest  # the Newton tolerance
PY
# step 5 was quiet: the restart's step 6 gets the network tangent at its start as the run did
grep -q "^5,.*" quiet/history.csv || fail "no step 5"
cp quiet/history.csv uninterrupted.csv
"$mpiexec" -np 2 "$fe2dem" quiet.prm --restart quiet/checkpoint-00005.h5 > restart.log 2>&1 || fail "restart: $(tail -3 restart.log)"
python3 "$repo/tests/apps/same_history.py" uninterrupted.csv quiet/history.csv \
  "quiet points: the restart from step 5" || fail "the restart from a quiet step differs"
echo "fe2dem_quiet_points: passed"
