#!/usr/bin/env bash
# An error raised on one rank only ends the whole 2-rank run (issue 28, 4), named, in a bounded time:
# in the RVE preparation (a time step above the critical step of some per-point packings only), in a
# step (FE2DEM_FAIL_AT, the solver's test hook, on either rank) and in a restart (one point's state in
# the checkpoint edited, or damaged on the disk, that point owned by rank 1); and a NaN in one RVE answer.
# usage: fe2dem_rank_errors.sh FE2DEM MPIEXEC PRM_DIR DAMAGE_CHECKPOINT
set -u
fe2dem=$1; mpiexec=$2; prm_dir=$3; damage=$4
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cd "$work" || exit 1

# biaxial_2d_small reduced to 1 x 2 cells of 30-disk packings, one per point
small() {
  sed -e 's/set subdivisions = 2, 4/set subdivisions = 1, 2/' \
      -e 's/set initialisation       = ensemble/set initialisation       = per point\n    set seed = 9/' \
      -e 's/number of particles  = 100/number of particles  = 30/' -e "s/time step = 4.5e-6/time step = $1/" \
      -e "s/set end time     = 1/set end time     = $2/" -e "s|output/fe2/biaxial_2d_small|$work/$3|" \
      "$prm_dir/fe2/biaxial_2d_small.prm"
}
# run NAME PRM [ENV...]: 2 ranks, at most 60 s; the exit code in $rc, the output in NAME.log
run() {
  local name=$1 prm=$2; shift 2
  env "$@" timeout 60 "$mpiexec" -np 2 "$fe2dem" $prm > "$name.log" 2>&1
  rc=$?
  [ $rc -eq 124 ] && fail "$name: hung (60 s): $(tail -5 "$name.log")"
  return 0
}

# 1. Preparation: the critical time step of these packings is 6.25e-6 to 6.6e-6 s times 0.9.
small 6.27e-6 0.25 prepare > prepare.prm
run prepare prepare.prm
[ $rc -eq 1 ] || fail "preparation: exit $rc, expected 1: $(tail -5 prepare.log)"
grep -q "material point (cell [0-9]*, q [0-9]) on rank [01]: parameter 'time step'" prepare.log ||
  fail "preparation: the point and the cause not named: $(cat prepare.log)"
echo "preparation: $(grep -o 'material point.*time step.' prepare.log)"

# 2. A step: either rank raises an error as step 2 starts, the other waits in the solver's collectives.
small 4.5e-6 0.375 step > step.prm
for r in 0 1; do
  run step$r step.prm FE2DEM_FAIL_AT="2 $r"
  [ $rc -eq 1 ] || fail "step, rank $r: exit $rc, expected 1: $(tail -5 step$r.log)"
  grep -q "step 2: the error that FE2DEM_FAIL_AT asks for" step$r.log || fail "step, rank $r: no message: $(cat step$r.log)"
  grep -q "raised on rank $r only: the other ranks are stopped by MPI_Abort, exit code 1" step$r.log ||
    fail "step, rank $r: the rank not named: $(cat step$r.log)"
  # the converged step is kept
  [ "$(tail -1 "step/history.csv" | cut -d, -f1)" = 1 ] || fail "step, rank $r: history.csv lost step 1"
  echo "step, rank $r: stopped, exit 1"
done
run step-bad step.prm FE2DEM_FAIL_AT="two"
[ $rc -eq 1 ] && grep -q "FE2DEM_FAIL_AT='two': expected 'STEP RANK'" step-bad.log || fail "a malformed FE2DEM_FAIL_AT: exit $rc"

# 3. A restart: the state of the last point (rank 1's on 2 ranks) names another point.
sed -e "s|$work/step|$work/full|" -e 's|set folder = .*|&\n  set checkpoint every = 1|' step.prm > full.prm
run full full.prm
[ $rc -eq 0 ] || fail "the run to restart from: exit $rc: $(tail -5 full.log)"
cp full/checkpoint-00002.h5 damaged.h5
"$damage" damaged.h5 -1 id > /dev/null || fail "damage_checkpoint"
sed -e "s|$work/full|$work/restarted|" full.prm > restarted.prm
run restarted "restarted.prm --restart damaged.h5"
[ $rc -eq 1 ] || fail "restart: exit $rc, expected 1: $(tail -5 restarted.log)"
grep -q "the state of material point (cell [0-9]*, q [0-9]) cannot be loaded: a saved material point state belongs to another point" \
  restarted.log || fail "restart: the point not named: $(cat restarted.log)"
# damaged on the disk: 64 bytes of one point's state, its checksum no longer matches (issue 28, 6)
cp full/checkpoint-00002.h5 damaged-bytes.h5
"$damage" damaged-bytes.h5 -1 bytes > /dev/null || fail "damage_checkpoint bytes"
run restarted-bytes "restarted.prm --restart damaged-bytes.h5"
[ $rc -eq 1 ] || fail "restart from damaged bytes: exit $rc, expected 1: $(tail -5 restarted-bytes.log)"
grep -q "the state of material point (cell [0-9]*, q [0-9]) cannot be loaded: its bytes in the file do not match their checksum" \
  restarted-bytes.log || fail "restart from damaged bytes: not named: $(cat restarted-bytes.log)"
run intact "restarted.prm --restart full/checkpoint-00002.h5"
[ $rc -eq 0 ] || fail "the intact checkpoint: exit $rc: $(tail -5 intact.log)"
echo "restart: an edited and a damaged point state refused, exit 1; the intact checkpoint restarts"

# 4. A NaN in one RVE's answer (issue 29, 3; FE2DEM_NAN_AT="N RANK", the pool's test hook, once): in the
# step's first evaluation it fails the predictor, the point named, and the step is cut back on every
# rank; in an evaluation of the line search it is stepped back from, named in the Newton line. Never
# written: history.csv stays finite and the run completes.
small 4.5e-6 0.375 nan > nan.prm
for at in "1 1" "1 0" "5 1"; do
  run nan nan.prm FE2DEM_NAN_AT="$at"
  [ $rc -eq 0 ] || fail "NaN at '$at': exit $rc: $(tail -5 nan.log)"
  grep -qi "nan\|inf" nan/history.csv && fail "NaN at '$at': history.csv holds a non-finite number"
  if [ "${at% *}" = 1 ]; then
    grep -q "step failed: material point (cell [0-9]*, q [0-9]): non-finite stress" nan.log &&
      grep -q "dt = 0.0625 after 1 cutbacks" nan.log || fail "NaN at '$at': no named cutback: $(cat nan.log)"
  else
    grep -q "line search .* (stepped back from material point (cell [0-9]*, q [0-9]): non-finite stress)" nan.log ||
      fail "NaN at '$at': the line search's step back not named: $(cat nan.log)"
  fi
  echo "NaN at evaluation '$at': caught, named, the run completes"
done
run nan-bad nan.prm FE2DEM_NAN_AT="x"
[ $rc -eq 1 ] && grep -q "FE2DEM_NAN_AT='x': expected 'EVALUATION RANK'" nan-bad.log || fail "a malformed FE2DEM_NAN_AT: exit $rc"
