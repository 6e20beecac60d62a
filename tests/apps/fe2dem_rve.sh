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

sed -e "s|output/rve/biaxial_2d|$work/run|" -e 's/set number of particles = 400/set number of particles = 100/' \
    -e 's/set target strain      = 0.1/set target strain      = 0.01/' "$prm_dir/biaxial_2d.prm" > "$work/small.prm"
"$exe" "$work/small.prm" > "$work/log.txt" 2>&1 || fail "short run failed: $(cat "$work/log.txt")"
for f in rve.csv parameters.prm prepared_packing.txt; do [ -s "$work/run/$f" ] || fail "no $f"; done
grep -q "^step,time,eps_xx" "$work/run/rve.csv" || fail "rve.csv header"
rows=$(grep -c "^[0-9]" "$work/run/rve.csv")
[ "$rows" -ge 5 ] || fail "rve.csv has $rows rows"
grep -qi "nan" "$work/run/rve.csv" && fail "NaN in rve.csv"
sed -e "s|output/rve/strain_path_2d|$work/path|" -e 's/set number of particles = 400/set number of particles = 100/' \
    -e 's/set increments         = 10/set increments         = 3/' "$prm_dir/strain_path_2d.prm" > "$work/path.prm"
"$exe" "$work/path.prm" > "$work/path.txt" 2>&1 || fail "strain path run failed: $(cat "$work/path.txt")"
rows=$(grep -c "^[0-9]" "$work/path/rve.csv")
[ "$rows" -eq 4 ] || fail "strain path: $rows rows, expected the start and 3 increments"
sed 's/set target strain tensor = -0.01, 0.005, 0.005, 0/set target strain tensor = -0.01, 0.005, 0.005/' \
    "$work/path.prm" > "$work/path3.prm"
out=$("$exe" "$work/path3.prm" 2>&1); rc=$?
[ $rc -eq 1 ] || fail "3-component strain tensor: exit code $rc"
echo "$out" | grep -q "target strain tensor" || fail "3-component strain tensor not named: $out"
echo "fe2dem-rve command line: all checks passed"
