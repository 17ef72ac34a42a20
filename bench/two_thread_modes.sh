#!/usr/bin/env bash
# Why two threads scale so unevenly on the seed scene: in each round, the 2-thread team
# (dem_bench_throughput scene --threads 2) and then two 1-thread processes side by side, pinned to
# the two cores (taskset), each timing the same push. Prints one line per round.
#   bench/two_thread_modes.sh [ROUNDS] [STEPS]   (defaults 8, 20000)
# On this virtual machine the team's throughput moves between rounds (1.04 to 1.35 times one
# thread) while the side-by-side processes stay near one thread's speed each: the cores do not
# slow each other's work; what varies is what the team shares, the data passed between the cores
# at every step (docs/performance.md, "Two threads").
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-8}
steps=${2:-20000}
cmake --build build -j2 --target dem_bench_throughput > /dev/null
b="build/bench/dem_bench_throughput scene --d50 0.005 --main-only 1 --steps $steps"
pps() { tail -1 | cut -d, -f6; }
$b --threads 1 > /dev/null 2>&1  # settles and caches the packing once
for r in $(seq "$rounds"); do
  one=$($b --threads 1 2> /dev/null | pps)
  team=$($b --threads 2 2> /dev/null | pps)
  taskset -c 0 $b --threads 1 2> /dev/null | pps > /tmp/demd_ttm_0 &
  taskset -c 1 $b --threads 1 2> /dev/null | pps > /tmp/demd_ttm_1
  wait
  /usr/bin/python3 -c "
import sys
one, team, p0, p1 = map(float, sys.argv[1:5])
print('round %s: one thread %.1f M, team of two %.1f M (%.2f x one), side by side %.1f M + %.1f M (%.2f and %.2f x one)'
      % (sys.argv[5], one / 1e6, team / 1e6, team / one, p0 / 1e6, p1 / 1e6, p0 / one, p1 / one))
" "$one" "$team" "$(cat /tmp/demd_ttm_0)" "$(cat /tmp/demd_ttm_1)" "$r"
done
rm -f /tmp/demd_ttm_0 /tmp/demd_ttm_1
