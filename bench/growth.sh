#!/usr/bin/env bash
# Cost per particle-step at N = 64000 (4^3 tiles of the compacted N = 1000 packing) over N = 1000, on
# one pinned core (issue "Foundation and the periodic DEM engine": the target is less than 1.2).
# The machine's speed drifts by 15-100 % over seconds to minutes, so both sizes run in one process
# (fe2dem-bench-dem --growth 4): the large one shears in slices of 10 steps, the small one runs as many
# particle-steps after each slice, both along the same 1000-step path (gamma = 0.01). Each round prints
# the ratio of the total times and the median and quartiles over its 100 slice pairs; the median over
# the rounds is the figure to quote.
#   usage: bench/growth.sh [ROUNDS=3] [CORE=1]      (about 35 s a round; builds first)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rounds=${1:-3}; core=${2:-1}
"$root/scripts/setup" > /dev/null
bench=$root/build/bin/fe2dem-bench-dem
growths=()
for r in $(seq "$rounds"); do
  g=$(taskset -c "$core" "$bench" --n 1000 --growth 4 --steps 1000 --json | python3 -c "import json, sys
d = json.load(sys.stdin)
print(f\"{d['growth']:.4f} N = {d['n_small']} {d['ns_per_particle_step_small']:.1f} ns, N = {d['n_large']} \"
      f\"{d['ns_per_particle_step_large']:.1f} ns per particle-step, slice median {d['growth_slice_median']:.3f}, \"
      f\"quartiles {d['growth_slice_q1']:.3f}-{d['growth_slice_q3']:.3f}\")")
  echo "round $r: growth $g"
  growths+=("${g%% *}")
done
python3 - "${growths[*]}" <<'PY'
import statistics, sys
g = [float(x) for x in sys.argv[1].split()]
print(f"median growth {statistics.median(g):.3f} over {len(g)} rounds (range {min(g):.3f}-{max(g):.3f})")
PY
