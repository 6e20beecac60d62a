#!/usr/bin/env bash
# Extremes of the contact parameters and of the scene (issue 29, part 3), on a 60-disk biaxial test to 1 %:
# friction 0 and 10, k_t/k_n 0 and 1, kappa = k_n / (p t) (the 2D stiffness level
# of Agnolin & Roux, PRE 76 (2007) 061302, disks of thickness t) from 10 to 1e6, a radius ratio of 10, a
# confinement of 1 Pa, and a packing file whose overlaps sit at the reader's tolerance. Each one runs to
# its end with finite rows, or is refused with its cause named (exit 1: before a step; exit 3: a target
# missed) - never a crash, a hang or a NaN. At kappa = 1e6 the preparation comes to the pressure and to
# balance but not to rest: the elastic energy is so small that the rattlers' kinetic energy keeps
# kinetic/elastic above its tolerance (Cundall's damping does not act on a particle without forces).
# usage: fe2dem_rve_extremes.sh FE2DEM_RVE PRM_DIR
set -u
exe=$1; prm_dir=$2
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
sed -e 's/set number of particles = 400/set number of particles = 60/' -e 's/set target strain      = 0.1/set target strain      = 0.01/' \
    -e "s#set folder = .*#set folder = $work/out#" "$prm_dir/biaxial_2d.prm" > "$work/base.prm"
# NAME | sed script | expected exit | what the output must say
while IFS='|' read -r name script expected message; do
  rm -rf "$work/out"
  sed "$script" "$work/base.prm" > "$work/v.prm"
  timeout 60 "$exe" "$work/v.prm" > "$work/v.log" 2>&1; rc=$?
  [ $rc -eq "$expected" ] || fail "$name: exit $rc, expected $expected: $(tail -3 "$work/v.log")"
  grep -qF "$message" "$work/v.log" || fail "$name: '$message' not in: $(tail -3 "$work/v.log")"
  if [ -f "$work/out/rve.csv" ]; then
    grep -v '^#' "$work/out/rve.csv" | grep -qiE '(^|,)[-+]?(nan|inf)' && fail "$name: a non-finite number in rve.csv"
  fi
  echo "$name: exit $rc"
done <<'CASES'
friction 0|s/set friction             = 0.5/set friction = 0/|0|done in
friction 10|s/set friction             = 0.5/set friction = 10/|0|done in
k_t = 0|s/set tangential stiffness = 5e4/set tangential stiffness = 0/|0|done in
k_t = k_n|s/set tangential stiffness = 5e4/set tangential stiffness = 1e5/|0|done in
k_n x 4|s/set normal stiffness     = 1e5/set normal stiffness = 4e5/;s/set tangential stiffness = 5e4/set tangential stiffness = 2e5/|1|parameter 'time step' = 4.5e-06 s is above the critical time step estimate
kappa 10|s/set normal stiffness     = 1e5/set normal stiffness = 2e3/;s/set tangential stiffness = 5e4/set tangential stiffness = 1e3/|0|done in
kappa 1e6|s/set normal stiffness     = 1e5/set normal stiffness = 2e8/;s/set tangential stiffness = 5e4/set tangential stiffness = 1e8/;s/set time step = 4.5e-6/set time step = 1e-7/;s/set seed                = 1/set seed = 1\n  set gas packing fraction = 0.45/;s/set target pressure = 1e5/set target pressure = 1e5\n  set maximum steps = 400000/|3|above 0.001 (particles still moving
radius ratio 10|s/set minimum radius      = 0.9e-3/set minimum radius = 0.2e-3/;s/set maximum radius      = 1.1e-3/set maximum radius = 2e-3\n  set gas packing fraction = 0.1/;s/set time step = 4.5e-6/set time step = 6e-7/|0|done in
radius ratio 10, the gas too dense|s/set minimum radius      = 0.9e-3/set minimum radius = 0.2e-3/;s/set maximum radius      = 1.1e-3/set maximum radius = 2e-3/|1|gas packing fraction 0.300000 is too high for a lattice start
confinement 1 Pa|s/set target pressure = 1e5/set target pressure = 1/;s/set confining pressure = 1e5/set confining pressure = 1/|3|the preparation did not converge within Preparation/maximum steps = 200000: p = 0 Pa, not the target
CASES
grep -q -- "p = -0 Pa" "$work/v.log" && fail "a negative zero pressure printed"
# A packing file whose overlaps sit at the reader's tolerance (0.05 R*): a square lattice of 16 disks of
# r = 1 mm, 4 contacts each with overlap 0.049 R* (read, prepared and loaded) or 0.051 R* (refused, named).
lattice() { # OVERLAP_IN_R*
  /usr/bin/python3 - "$1" <<'PY'
import sys
r = 1e-3; a = 2 * r - float(sys.argv[1]) * r / 2
print("fe2dem packing 1\ndim 2\ncell\n%r 0\n0 %r\nparticles 16" % (4 * a, 4 * a))
for i in range(4):
    for j in range(4):
        print("%r %r %r" % ((i + 0.5) * a, (j + 0.5) * a, r))
PY
}
lattice 0.049 > "$work/at.txt"; lattice 0.051 > "$work/over.txt"
for f in at over; do
  rm -rf "$work/out"
  sed "s|subsection Packing|subsection Packing\n  set file = $work/$f.txt|" "$work/base.prm" > "$work/$f.prm"
  timeout 60 "$exe" "$work/$f.prm" > "$work/$f.log" 2>&1; rc=$?
  if [ $f = at ]; then
    [ $rc -eq 0 ] || [ $rc -eq 3 ] || fail "overlaps at the tolerance: exit $rc: $(tail -3 "$work/$f.log")"
    grep -v '^#' "$work/out/rve.csv" | grep -qiE '(^|,)[-+]?(nan|inf)' && fail "overlaps at the tolerance: a non-finite number"
  else
    [ $rc -eq 1 ] && grep -q "overlap by 0.051" "$work/$f.log" || fail "overlaps above the tolerance: exit $rc: $(tail -3 "$work/$f.log")"
  fi
  echo "packing file with overlaps $f the tolerance: exit $rc"
done
echo "extremes: every case ran or was refused with its cause"
