#!/usr/bin/env bash
# Cost per particle-step at N = 64000 (4^3 tiles of the compacted N = 1000 packing) over N = 1000, on
# one pinned core (issue "Foundation and the periodic DEM engine": the target is less than 1.2). The
# machine's speed drifts by 15-30 % over minutes, so each round runs N = 1000, N = 64000, N = 1000
# back to back and takes the ratio within the round (over the mean of the two small runs); the median
# over the rounds is the figure to quote, and the ratio of the fastest runs of each size a check.
# Both sizes shear the same path, 1000 steps (gamma = 0.01): the replicas are the same packing, so that
# only the size differs (a longer small run would reach another state, with other contact counts).
#   usage: bench/growth.sh [ROUNDS=8] [CORE=1]      (about 15 s a round; builds first)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rounds=${1:-8}; core=${2:-1}
"$root/scripts/setup" > /dev/null
bench=$root/build/bin/fe2dem-bench-dem
cost() { # tile steps -> ns per particle-step
  taskset -c "$core" "$bench" --n 1000 --tile "$1" --steps "$2" --json |
    python3 -c "import json, sys; print(1e9 / json.load(sys.stdin)['particle_steps_per_second'])"
}
ratios=(); smalls=(); larges=()
for r in $(seq "$rounds"); do
  before=$(cost 1 1000); large=$(cost 4 1000); after=$(cost 1 1000)
  ratio=$(python3 -c "print(f'{2 * $large / ($before + $after):.3f}')")
  ratios+=("$ratio"); smalls+=("$before" "$after"); larges+=("$large")
  printf 'round %d: N = 1000 %.1f / %.1f ns, N = 64000 %.1f ns per particle-step, ratio %s\n' \
    "$r" "$before" "$after" "$large" "$ratio"
done
python3 - "${ratios[*]}" "${smalls[*]}" "${larges[*]}" <<'PY'
import statistics, sys
ratios, smalls, larges = ([float(x) for x in a.split()] for a in sys.argv[1:])
print(f"median ratio {statistics.median(ratios):.3f} over {len(ratios)} rounds; "
      f"fastest runs {min(larges):.1f} / {min(smalls):.1f} ns = {min(larges) / min(smalls):.3f}")
PY
