#!/usr/bin/env bash
# Checkpoint and restart (issue "FE2 coupling", 4): a run restarted from its step-2 checkpoint writes
# the history.csv and newton.csv of the uninterrupted run (every column but those measured by the
# clock, bitwise on the same number of ranks), for von Mises plasticity and for DEM RVEs; on another
# number of ranks the difference is printed and bounded; bad checkpoints, and DEM parameters that
# differ from the checkpoint's, are named and exit 1; RVE states moved between ranks by the load
# balancing change no answer either.
# usage: fe2dem_restart.sh FE2DEM MPIEXEC PRM_DIR
set -u
here=$(cd "$(dirname "$0")" && pwd)
fe2dem=$1; mpiexec=$2; prm_dir=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cd "$work" || exit 1

# compare.py A B MODE: MODE exact (every column but the clock's, as text) or a relative bound.
cat > compare.py <<'PY'
import csv, sys
# Owners follow the measured costs: the per-rank work and the migrations are the clock's too.
clock = {"wall_time", "point_seconds_total", "point_seconds_slowest_rank", "rank_imbalance", "rank_work_imbalance",
         "migrated_points"}
a = list(csv.DictReader(open(sys.argv[1])))
b = list(csv.DictReader(open(sys.argv[2])))
assert len(a) == len(b) and len(a) > 3, (len(a), len(b))
assert list(a[0].keys()) == list(b[0].keys()), "other columns"
columns = [c for c in a[0] if c not in clock]
if sys.argv[3] == "exact":
    for x, y in zip(a, b):
        for c in columns:
            assert x[c] == y[c], (x["step"], c, x[c], y[c])
    print(sys.argv[4], "history.csv identical in", len(columns), "columns over", len(a), "rows")
else:
    # Against the range of the column's family (reaction_*, stress_*, ...): a zero reaction is noise.
    # The final Newton residual is noise of its own (below the tolerance) and not compared.
    # Work counters (Newton iterations, DEM steps, probes) follow the Newton path, which round-off
    # changes: reported, not compared.
    family = lambda c: c.split("_")[0]
    physical = {"step", "time", "load", "reaction", "stress", "strain", "mean", "error"}
    counters = [c for c in columns if family(c) not in physical and c != "residual"]
    changed = [c for c in counters if any(x[c] != y[c] for x, y in zip(a, b))]
    print(sys.argv[4], "work counters that differ:", ", ".join(changed) or "none")
    columns = [c for c in columns if family(c) in physical]
    ranges = {}
    for c in columns:
        ranges[family(c)] = max([ranges.get(family(c), 0.0)] + [abs(float(r[c])) for r in a])
    worst, where = 0.0, ""
    for c in columns:
        scale = ranges[family(c)] or 1.0
        for x, y in zip(a, b):
            d = abs(float(x[c]) - float(y[c])) / scale
            if d > worst:
                worst, where = d, "%s at step %s" % (c, x["step"])
    print(sys.argv[4], "largest difference %.3g of the column's range (%s)" % (worst, where))
    assert worst <= float(sys.argv[3]), worst
PY

# 1. von Mises plate with a hole, 5 steps on 2 ranks, a checkpoint every 2 steps.
sed -e "s|output/macro/plate_hole_plastic_2d|$work/plastic\n  set checkpoint every = 2\n  set checkpoints kept = 0|" \
    "$prm_dir/macro/plate_hole_plastic_2d.prm" > plastic.prm
sed -e "s|$work/plastic|$work/plastic2|" plastic.prm > plastic2.prm
sed -e "s|$work/plastic|$work/plastic1|" plastic.prm > plastic1.prm
"$mpiexec" -np 2 "$fe2dem" plastic.prm > plastic.log 2>&1 || fail "plastic run: $(tail -3 plastic.log)"
for s in 00002 00004 00005; do [ -s "plastic/checkpoint-$s.h5" ] || fail "no checkpoint-$s.h5"; done
[ -e plastic/checkpoint-00002.h5.partial ] && fail "a temporary checkpoint was left behind"
"$mpiexec" -np 2 "$fe2dem" plastic2.prm --restart plastic/checkpoint-00002.h5 > plastic2.log 2>&1 ||
  fail "plastic restart: $(tail -3 plastic2.log)"
grep -q "restarted from plastic/checkpoint-00002.h5 (written on 2 ranks): step 2" plastic2.log || fail "no restart report"
grep -q "the fields of steps up to 2 stay in $work/plastic/" plastic2.log || fail "no note on the fields left in the first folder"
python3 compare.py plastic/history.csv plastic2/history.csv exact "von Mises, 2 ranks:" || fail "plastic restart differs"
cmp -s plastic/newton.csv plastic2/newton.csv || fail "newton.csv differs after a restart"
# The rows up to the checkpoint are the stored ones, wall time included.
[ "$(head -4 plastic/history.csv)" = "$(head -4 plastic2/history.csv)" ] || fail "the stored history rows changed"
"$fe2dem" plastic1.prm --restart plastic/checkpoint-00002.h5 > plastic1.log 2>&1 || fail "1-rank restart: $(tail -3 plastic1.log)"
python3 compare.py plastic/history.csv plastic1/history.csv 1e-8 "von Mises, 2 -> 1 rank:" || fail "1-rank restart differs"

# A run stopped by its Newton settings leaves a checkpoint of its last converged step; the same case
# with other settings continues from it to the end.
sed -e "s|$work/plastic1|$work/stopped|" -e "s|  set displacement tolerance = 1e-10|&\n  set maximum iterations = 4|" \
    -e "s|  set maximum step = 0.2|&\n  set maximum cutbacks = 1|" plastic1.prm > stopped.prm
"$fe2dem" stopped.prm > stopped.log 2>&1; rc=$?
[ $rc -eq 3 ] || fail "the run with 4 Newton iterations allowed: exit code $rc, expected 3"
grep -q "checkpoint of step 2 in $work/stopped/checkpoint-00002.h5" stopped.log || fail "no checkpoint at the stop: $(tail -3 stopped.log)"
sed -e "s|$work/plastic1|$work/continued|" plastic1.prm > continued.prm
"$fe2dem" continued.prm --restart stopped/checkpoint-00002.h5 > continued.log 2>&1 || fail "continuing a stopped run: $(tail -3 continued.log)"
grep -q "done, [0-9]* steps to t = 1" continued.log || fail "the continued run did not reach t = 1"

# Older checkpoints beyond 'checkpoints kept' are deleted.
sed -e "s|$work/plastic|$work/kept|" -e "s|checkpoint every = 2|checkpoint every = 1|" -e "s|checkpoints kept = 0|checkpoints kept = 2|" \
    plastic.prm > kept.prm
"$fe2dem" kept.prm > kept.log 2>&1 || fail "kept run: $(tail -3 kept.log)"
[ "$(ls kept/checkpoint-*.h5 | xargs -n1 basename | tr '\n' ' ')" = "checkpoint-00004.h5 checkpoint-00005.h5 " ] ||
  fail "checkpoints kept = 2 left $(ls kept)"

# 2. Bad checkpoints: named, exit code 1, no run.
expect_error() { # prm checkpoint message
  "$fe2dem" "$1" --restart "$2" > err.log 2>&1; rc=$?
  [ $rc -eq 1 ] || fail "--restart $2 with $1: exit code $rc"
  grep -q "$3" err.log || fail "--restart $2 with $1: no '$3' in: $(cat err.log)"
  grep -q "uncaught" err.log && fail "--restart $2: deal.II's uncaught-exception notice"
  return 0
}
expect_error plastic1.prm missing.h5 "cannot open the checkpoint file 'missing.h5'"
echo "not hdf5" > text.h5
expect_error plastic1.prm text.h5 "not an HDF5 file, or truncated"
head -c 100000 plastic/checkpoint-00002.h5 > truncated.h5
expect_error plastic1.prm truncated.h5 "not an HDF5 file, or truncated"
sed -e "s|global refinements = 2|global refinements = 1|" plastic1.prm > coarse.prm
expect_error coarse.prm plastic/checkpoint-00002.h5 "holds the states of 1280 material points, this run has 320"
sed -e "s|plate half width   = 1|plate half width   = 1.5|" plastic1.prm > wide.prm
expect_error wide.prm plastic/checkpoint-00002.h5 "has other vertices in the checkpoint"
sed -e "s|set model             = von mises|set model = linear elastic|" plastic1.prm > elastic.prm
expect_error elastic.prm plastic/checkpoint-00002.h5 "written with the material 'von mises', the prm has 'linear elastic'"
sed -e "s|set dimension = 2|set dimension = 3|" -e "s|global refinements = 2|global refinements = 0|" plastic1.prm > three.prm
expect_error three.prm plastic/checkpoint-00002.h5 "a 2D run, the prm asks for 3D"

# 3. DEM RVEs (100 disks, contact histories in the state) on a 2 x 2 mesh under u = t E x on every
# side, 4 steps; points migrate between the ranks at every step (rebalance every = 1). A restarted
# run prepares no packing (its RVEs start as uncompacted gases): every state comes from the file.
source "$here/fe2_case.sh"
write_fe2 dem "2, 2" "$homogeneous" "    set rebalance every = 1" "  set checkpoint every = 2"
sed -e "s|$work/dem|$work/dem2|" dem.prm > dem2.prm
sed -e "s|$work/dem|$work/dem1|" dem.prm > dem1.prm
"$mpiexec" -np 2 "$fe2dem" dem.prm > dem.log 2>&1 || fail "DEM run: $(tail -3 dem.log)"
"$mpiexec" -np 2 "$fe2dem" dem2.prm --restart dem/checkpoint-00002.h5 > dem2.log 2>&1 || fail "DEM restart: $(tail -3 dem2.log)"
python3 compare.py dem/history.csv dem2/history.csv exact "DEM RVEs, 2 ranks:" || fail "DEM restart differs"
cmp -s dem/newton.csv dem2/newton.csv || fail "DEM newton.csv differs after a restart"
"$fe2dem" dem1.prm --restart dem/checkpoint-00002.h5 > dem1.log 2>&1 || fail "DEM 1-rank restart: $(tail -3 dem1.log)"
python3 compare.py dem/history.csv dem1/history.csv 1e-3 "DEM RVEs, 2 -> 1 rank:" || fail "DEM 1-rank restart differs"
# A prm whose DEM parameters differ from the checkpoint's RVEs is refused with them named (on 2 ranks:
# every rank stops with the same message), and goes on with the checkpoint's values, as said in the
# log, only with --accept-checkpoint-parameters.
sed -e "s|$work/dem|$work/demk|" -e "s|set normal stiffness = 1e5|set normal stiffness = 2e5|" \
    -e "s|set friction = 0.5|set friction = 0.4|" -e "s|set time step = 4.5e-6|set time step = 3e-6|" dem.prm > demk.prm
grep -q "normal stiffness = 2e5" demk.prm || fail "the changed prm"
"$mpiexec" -np 2 "$fe2dem" demk.prm --restart dem/checkpoint-00002.h5 > demk.log 2>&1; rc=$?
[ $rc -eq 1 ] || fail "a restart with changed DEM parameters: exit code $rc, expected 1"
grep -q "normal stiffness = 200000 (checkpoint: 100000)" demk.log || fail "the stiffness not named: $(cat demk.log)"
grep -q "friction = 0.4 (checkpoint: 0.5)" demk.log || fail "the friction not named: $(cat demk.log)"
grep -q "time step = 3e-06 (checkpoint: 4.5e-06)" demk.log || fail "the time step not named: $(cat demk.log)"
"$mpiexec" -np 2 "$fe2dem" demk.prm --restart dem/checkpoint-00002.h5 --accept-checkpoint-parameters > demk.log 2>&1 ||
  fail "accepted restart: $(tail -3 demk.log)"
grep -q "the RVEs go on with the checkpoint's parameters, not the prm's: normal stiffness = 200000" demk.log ||
  fail "the accepted differences are not in the log: $(head -20 demk.log)"
python3 compare.py dem/history.csv demk/history.csv exact "DEM RVEs, checkpoint parameters accepted:" ||
  fail "the accepted restart did not go on with the checkpoint's parameters"
"$fe2dem" demk.prm --restart dem/checkpoint-00002.h5 --accept-everything > err.log 2>&1; rc=$?
[ $rc -eq 2 ] || fail "an unknown restart option: exit code $rc, expected 2"

# 4. Strongly uneven RVE cost (prm/fe2/uneven_2d.prm, reduced: 100 disks, 4 steps): the loaded
# RVEs, all on one rank at first, are spread by measured cost; moving states changes no answer.
sed -e "s|output/fe2/uneven_2d|$work/balanced|" -e "s|number of particles  = 400|number of particles  = 100|" \
    -e "s|step  = 0.0625|step  = 0.25|" "$prm_dir/fe2/uneven_2d.prm" > balanced.prm
sed -e "s|$work/balanced|$work/unbalanced|" -e "s|rebalance every      = 1|rebalance every      = 0|" balanced.prm > unbalanced.prm
"$mpiexec" -np 2 "$fe2dem" balanced.prm > balanced.log 2>&1 || fail "uneven run: $(tail -3 balanced.log)"
"$mpiexec" -np 2 "$fe2dem" unbalanced.prm > unbalanced.log 2>&1 || fail "uneven run without rebalancing: $(tail -3 unbalanced.log)"
grep -q "material-point work per rank" balanced.log || fail "no per-rank work summary"
python3 compare.py balanced/history.csv unbalanced/history.csv exact "rebalanced vs fixed owners:" || fail "rebalancing changed an answer"
python3 - balanced/history.csv unbalanced/history.csv <<'PY' || fail "rebalancing"
import csv, sys
on, off = (list(csv.DictReader(open(f))) for f in sys.argv[1:3])
moved = sum(float(r["migrated_points"]) for r in on)
assert moved > 0 and all(float(r["migrated_points"]) == 0 for r in off), moved
print("rebalancing: %d RVE states moved; DEM steps per step %s" % (moved, [r["dem_steps"] for r in on[1:]]))
PY
echo "restart: all checks passed"
