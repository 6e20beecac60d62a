#!/usr/bin/env bash
# Macro load steps far above the examples' (issue 29, 2): plate_hole_plastic_2d (von Mises) and a reduced
# biaxial_2d_small (FE2, 1 x 2 cells of 30-disk packings, 2 ranks) with their initial and maximum steps
# 3, 10 and 30 times the defaults (at most the end time: the whole load in one step). Each run completes (the cutbacks recover) or stops with exit 3, the
# cause said and the last converged state written; never a non-finite number in its CSVs.
# usage: fe2dem_load_steps.sh FE2DEM MPIEXEC PRM_DIR
set -u
fe2dem=$1; mpiexec=$2; prm_dir=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cd "$work" || exit 1

scaled() { # FILE FACTOR NAME: initial and maximum step times FACTOR, the output in NAME
  /usr/bin/python3 - "$1" "$2" "$work/$3" <<'PY'
import re, sys
text, k, out = open(sys.argv[1]).read(), float(sys.argv[2]), sys.argv[3]
end = float(re.search(r"set end time *= *([0-9.e+-]+)", text).group(1))
for key in ("initial step", "maximum step"):  # at most the whole load in one step
    text = re.sub(r"(set %s *= *)([0-9.e+-]+)" % key, lambda m: m.group(1) + repr(min(float(m.group(2)) * k, end)), text)
text = re.sub(r"set folder *= .*", "set folder = " + out, text)
text = text.replace("set subdivisions = 2, 4", "set subdivisions = 1, 2")
text = text.replace("number of particles  = 100", "number of particles  = 30")
print(text)
PY
}
for case in macro/plate_hole_plastic_2d fe2/biaxial_2d_small; do
  for k in 3 10 30; do
    name=$(basename $case)-x$k
    scaled "$prm_dir/$case.prm" $k $name > $name.prm
    ranks=1; [ "${case%%/*}" = fe2 ] && ranks=2
    timeout 300 "$mpiexec" -np $ranks "$fe2dem" $name.prm > $name.log 2>&1; rc=$?
    [ $rc -eq 124 ] && fail "$name: hung: $(tail -5 $name.log)"
    [ $rc -eq 0 ] || [ $rc -eq 3 ] || fail "$name: exit $rc: $(tail -5 $name.log)"
    [ -s $name/history.csv ] || fail "$name: no history.csv"
    grep -qiE "(^|,)[-+]?(nan|inf)" $name/history.csv $name/newton.csv && fail "$name: a non-finite number written"
    if [ $rc -eq 3 ]; then
      grep -q "checkpoint of step" $name.log || fail "$name: exit 3 without the last converged state: $(tail -5 $name.log)"
    fi
    steps=$(($(wc -l < $name/history.csv) - 2)); cut=$(awk -F, 'NR > 1 { s += $6 } END { print s }' $name/history.csv)
    echo "$name: exit $rc, $steps steps, $cut cutbacks"
  done
done
