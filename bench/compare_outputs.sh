#!/usr/bin/env bash
# Do two builds give the same results? Runs fe2dem-rve on prm/rve/{biaxial_2d,strain_path_2d,
# simple_shear_3d}.prm and on a Hertz-Mindlin variant of strain_path_2d, and fe2dem on 2 ranks on
# prm/fe2/biaxial_2d_small.prm (scripts/run-example's case) and prm/fe2/uneven_2d.prm, with the binaries
# of OLD_BIN and NEW_BIN (e.g. a build of an earlier commit and build/bin), and compares rve.csv and
# history.csv as text in every column but the clock's (wall time, RVE seconds, rank imbalance, and the
# migrations, which follow the measured CPU time). Exit 0 when all are the same. About 4 minutes.
# usage: bench/compare_outputs.sh OLD_BIN NEW_BIN [WORK_DIR]
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 OLD_BIN NEW_BIN [WORK_DIR]" >&2; exit 2; }
old=$(cd "$1" && pwd); new=$(cd "$2" && pwd)
repo=$(cd "$(dirname "$0")/.." && pwd)
work=${3:-$(mktemp -d)}
mkdir -p "$work"; work=$(cd "$work" && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
python3 - "$repo/prm/rve/strain_path_2d.prm" "$work/hertz_2d.prm" <<'PY'
import sys
s = open(sys.argv[1]).read()
s = s.replace("set law = linear", "set law = hertz mindlin\n  subsection Hertz Mindlin\n    set Young's modulus = 1e9\n"
              "    set normal damping ratio = 0.2\n    set friction = 0.5\n    set rolling friction = 0.05\n  end")
s = s.replace("output/rve/strain_path_2d", "output/rve/strain_path_2d_hertz")
open(sys.argv[2], "w").write(s)
PY
run() { # BIN OUT
  local bin=$1 out=$2; mkdir -p "$out"; (
  cd "$work"
  for c in biaxial_2d strain_path_2d simple_shear_3d; do
    "$bin/fe2dem-rve" "$repo/prm/rve/$c.prm" > "$out/rve_$c.log" 2>&1; cp "output/rve/$c/rve.csv" "$out/rve_$c.csv"
  done
  "$bin/fe2dem-rve" hertz_2d.prm > "$out/rve_hertz.log" 2>&1; cp output/rve/strain_path_2d_hertz/rve.csv "$out/rve_hertz.csv"
  mpirun -np 2 "$bin/fe2dem" "$repo/prm/fe2/biaxial_2d_small.prm" > "$out/small.log" 2>&1
  cp output/fe2/biaxial_2d_small/history.csv "$out/small_history.csv"
  mpirun -np 2 "$bin/fe2dem" "$repo/prm/fe2/uneven_2d.prm" > "$out/uneven.log" 2>&1
  cp output/fe2/uneven_2d/history.csv "$out/uneven_history.csv" )
}
run "$old" "$work/old"
run "$new" "$work/new"
python3 - "$work/old" "$work/new" <<'PY'
import sys
a, b = sys.argv[1], sys.argv[2]
clock = ("wall", "seconds", "imbalance", "migrated")
same_all = True
for name in ["rve_biaxial_2d.csv", "rve_strain_path_2d.csv", "rve_simple_shear_3d.csv", "rve_hertz.csv",
             "small_history.csv", "uneven_history.csv"]:
    A = [l.strip().split(",") for l in open(f"{a}/{name}") if not l.startswith("#")]
    B = [l.strip().split(",") for l in open(f"{b}/{name}") if not l.startswith("#")]
    if A[0] != B[0] or len(A) != len(B):
        print(f"{name}: other columns or rows"); same_all = False; continue
    keep = [i for i, h in enumerate(A[0]) if not any(c in h for c in clock)]
    same = all([r[i] for i in keep] == [s[i] for i in keep] for r, s in zip(A[1:], B[1:]))
    same_all &= same
    print(f"{name}: {len(A) - 1} rows, {len(keep)} of {len(A[0])} columns: {'the same' if same else 'DIFFERENT'}")
print("all the same" if same_all else "DIFFERENCES")
sys.exit(0 if same_all else 1)
PY
