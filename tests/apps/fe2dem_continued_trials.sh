#!/usr/bin/env bash
# Continued trials (issue 25, 2) in an FE2 run on 2 ranks: prm/fe2/biaxial_2d_small.prm to t = 0.5 (the
# peak and a step past it) with the relaxed tangent and the inertial-number drive, every Newton trial
# started from the converged state, or from the last trial (`trial start = last trial`). Asserted: the
# continued trials' evaluations cost on average under half of the others' (a correction drives only its
# change), the axial stress within 2 % of the other run at every step (the 100-disk ensemble scatter is
# 8 %), the lateral stress at the applied pressure within the Newton tolerance, and a restart from step 2
# writing the same history (a step starts from its committed states: no trial crosses a checkpoint).
# usage: fe2dem_continued_trials.sh FE2DEM MPIEXEC
set -euo pipefail
fe2dem=$1 mpiexec=$2
repo=$(cd "$(dirname "$0")/../.." && pwd)
. "$repo/tests/apps/fe2_case.sh" # makes $work, goes there, defines fail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

case_prm() { # name trial-start: the prm with its entries set again at the end (ParameterHandler keeps the last)
  cat "$repo/prm/fe2/biaxial_2d_small.prm" - > "$1.prm" <<PRM
subsection Time
  set end time = 0.5
end
subsection Material
  subsection DEM RVE
    set tangent = relaxed
    set loading inertial number = 5e-4
    set trial start = $2
  end
end
subsection Output
  set folder = $work/$1
  set checkpoint every = 1
  set checkpoints kept = 0
end
PRM
}
case_prm continued "last trial"
case_prm restarted "converged state"
"$mpiexec" -np 2 "$fe2dem" continued.prm > continued.log 2>&1 || fail "continued run: $(tail -3 continued.log)"
"$mpiexec" -np 2 "$fe2dem" restarted.prm > restarted.log 2>&1 || fail "restarted run: $(tail -3 restarted.log)"
python3 - continued/history.csv restarted/history.csv <<'PY' || fail "continued trials"
import csv, sys
c = list(csv.DictReader(open(sys.argv[1])))
r = list(csv.DictReader(open(sys.argv[2])))
assert len(c) == len(r) == 5, (len(c), len(r))
per = lambda rows: sum(float(x["dem_steps"]) for x in rows) / sum(float(x["point_evaluations"]) for x in rows)
peak = max(abs(float(x["stress_yy"])) for x in r)
axial = max(abs(float(a["stress_yy"]) - float(b["stress_yy"])) for a, b in zip(c, r)) / peak
lateral = max(abs(float(x["stress_xx"]) + 1e5) for x in c[1:]) / 1e5
print(f"continued trials: {per(c):.0f} DEM steps an evaluation against {per(r):.0f}; axial stress off the other run "
      f"by {axial:.2g} of its peak, lateral stress off 100 kPa by {lateral:.2g}")
assert per(c) < 0.5 * per(r)
assert axial < 0.02, axial
assert lateral < 0.02, lateral
assert all(int(x["cutbacks"]) == 0 for x in c)
PY
cp continued/history.csv uninterrupted.csv
"$mpiexec" -np 2 "$fe2dem" continued.prm --restart continued/checkpoint-00002.h5 > restart.log 2>&1 ||
  fail "restart: $(tail -3 restart.log)"
python3 "$repo/tests/apps/same_history.py" uninterrupted.csv continued/history.csv \
  "continued trials: the restart from step 2" || fail "the restart of continued trials differs"
echo "fe2dem_continued_trials: passed"
