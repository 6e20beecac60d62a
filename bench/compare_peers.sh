#!/usr/bin/env bash
# fe2dem against LAMMPS and YADE on the standard periodic RVE, measured in one run on this machine
# (the machines are shared and noisy: compare ratios, not absolute times).
#   usage: bench/compare_peers.sh [PEERS_DIR]      (default ../shared/peers; about 15 minutes)
# Installs yade and lammps from Debian if missing, copies the peer scripts to a scratch folder, prepares
# their compacted states, then times the shear loop of every code, single core, and prints the table.
# fe2dem and LAMMPS run in FE2DEM_COMPARE_ROUNDS alternating pairs (default 5): the machine's speed drifts
# by 10-20 % within minutes, so the table gives the median of the pair ratios and their range.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
peers_src=${1:-$root/../shared/peers}
[ -d "$peers_src" ] || { echo "compare_peers: no peer scripts at $peers_src" >&2; exit 2; }
for p in yade lammps; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="${missing:-} $p"
done
if [ -n "${missing:-}" ]; then
  sudo_cmd=(); [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends $missing
fi
"$root/scripts/setup" > /dev/null

work=${FE2DEM_PEERS_WORK:-$root/build/bench-peers}
mkdir -p "$work"
if [ ! -d "$work/peers" ]; then cp -r "$peers_src" "$work/peers"; chmod -R u+w "$work/peers"; fi
cd "$work/peers"
mkdir -p logs
[ -f common/init_8000.txt ] || bash run_bench.sh init > logs/init.out 2>&1
if [ ! -f logs/lmp_state_8000.restart ] || [ ! -f logs/yade_state_8000_cundall.yade.gz ]; then
  bash run_bench.sh compress | tee logs/compress.out   # about 10 minutes
fi
[ -f floor/floor ] || g++ -O3 -march=native -fopenmp -o floor/floor floor/floor.cpp

results="$work/results.jsonl"; : > "$results"
run_fe2dem() {  # N TILE STEPS [extra options]
  OMP_NUM_THREADS=1 "$root/build/bin/fe2dem-bench-dem" --n "$1" --tile "$2" --steps "$3" "${@:4}" --json |
    python3 -c "import sys,json; d=json.load(sys.stdin); d['tool']='fe2dem'; d['round']=$round; print(json.dumps(d))" >> "$results"
}
run_lammps() {   # N STEPS (not "lmp": that would shadow the LAMMPS binary)
  (cd lammps && OMP_NUM_THREADS=1 lmp -in in.shear -var N "$1" -var NSTEPS "$2" -var TAG cmp \
     -log ../logs/lmp_cmp_$1.log > ../logs/lmp_cmp_$1.out 2>&1)
  python3 lammps/parse_lmp.py logs/lmp_cmp_$1.log "$1" 1 cmp logs | sed -n 's/^SHEAR //p' |
    python3 -c "import sys,json; d=json.loads(sys.stdin.read()); d['round']=$round; print(json.dumps(d))" >> "$results"
}
run_yade() {   # N STEPS
  (cd yade && OMP_NUM_THREADS=1 yade -j1 -n -x rve_peri.py shear "$1" cundall "$2" cmp > ../logs/yade_cmp_$1.log 2>&1)
  sed -n 's/^SHEAR //p' logs/yade_cmp_$1.log >> "$results"
}
run_floor() {   # N STEPS
  OMP_NUM_THREADS=1 floor/floor logs/lmp_state_$1.dump 1 "$2" 5 | grep 'kernel=full+int' |
    python3 -c "import sys,re; l=sys.stdin.read(); g=lambda k: float(re.search(k+r'=(\S+)', l).group(1)); import json; print(json.dumps(dict(tool='floor', N=int(g('N')), contact_steps_per_s=g('contact_steps_per_s'), particle_steps_per_s=g('particle_steps_per_s'))))" >> "$results"
}
q=${FE2DEM_COMPARE_STEPS_DIVISOR:-1}   # > 1 for a quick trial of the script itself
rounds=${FE2DEM_COMPARE_ROUNDS:-5}
echo "timing (single core): fe2dem and LAMMPS in $rounds alternating pairs, YADE, floor ..."
# fe2dem shears the very packing LAMMPS compacted (same contacts)
for round in $(seq 1 "$rounds"); do
  for n in 1000 8000; do
    run_fe2dem $n 1 $((20000 / q)) --lammps-dump logs/lmp_state_$n.dump; run_lammps $n $((20000 / q))
  done
done
round=1
run_yade 1000 $((20000 / q)); run_floor 1000 $((4000 / q))
run_yade 8000 $((5000 / q)); run_floor 8000 $((1000 / q))
# the growth N = 64000 over N = 1000, both sizes in one process along the same path (bench/growth.sh)
OMP_NUM_THREADS=1 "$root/build/bin/fe2dem-bench-dem" --n 1000 --growth 4 --steps $((1000 / q)) --json |
  python3 -c "import sys,json; d=json.load(sys.stdin); d['tool']='fe2dem-growth'; print(json.dumps(d))" >> "$results"
python3 - "$results" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
def rates(tool, n):  # contact-steps per second of the shear runs, in round order
    out = []
    for r in sorted((r for r in rows if r.get('tool') == tool and (r.get('N') or r.get('n_particles')) == n
                     and r.get('compaction_steps', 0) == 0), key=lambda r: r.get('round', 1)):
        out.append(r.get('contact_steps_per_s') or r.get('contact_steps_per_second'))
    return out
print("| N | fe2dem contact-steps/s | LAMMPS | YADE | floor | fe2dem/LAMMPS (range) | fe2dem/YADE | ns per contact-step (fe2dem) |")
print("|---|---|---|---|---|---|---|---|")
for n in (1000, 8000):
    f, l, y, fl = rates('fe2dem', n), rates('lammps', n), rates('yade', n), rates('floor', n)
    med = lambda v: statistics.median(v) if v else None
    fmt = lambda v: '%.3e' % v if v else '-'
    pairs = [a / b for a, b in zip(f, l)]
    lam = ('%.2f (%.2f-%.2f, %d pairs)' % (med(pairs), min(pairs), max(pairs), len(pairs))) if pairs else '-'
    yad = '%.2f' % (med(f) / med(y)) if f and y else '-'
    print(f"| {n} | {fmt(med(f))} | {fmt(med(l))} | {fmt(med(y))} | {fmt(med(fl))} | {lam} | {yad} | {1e9 / med(f):.1f} |")
g = next((r for r in rows if r.get('tool') == 'fe2dem-growth'), None)
if g:
    print(f"\ncost per particle-step, N = 64000 (4^3 tiles of the N = 1000 packing) vs N = 1000, in one process: "
          f"{g['growth']:.3f}x (slice median {g['growth_slice_median']:.3f}, quartiles "
          f"{g['growth_slice_q1']:.3f}-{g['growth_slice_q3']:.3f})")
PY
echo "raw results: $results"
