#!/usr/bin/env bash
# Throughput of the seed scene on one thread pinned to each core in turn, several rounds:
# shows whether the cores of this (virtual) machine run at the same speed. They need not: the
# step's division among threads follows their measured speeds (ARCHITECTURE.md, "Threads").
#   bench/core_speeds.sh [ROUNDS]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-3}
cmake --build build -j2 --target dem_bench_throughput > /dev/null
for r in $(seq "$rounds"); do
  for c in $(seq 0 $(($(nproc) - 1))); do
    v=$(taskset -c "$c" build/bench/dem_bench_throughput scene --d50 0.005 --steps 2000 --threads 1 --main-only 1 2>/dev/null |
        tail -1 | cut -d, -f6)
    echo "round $r core $c: $v particle-steps/s"
  done
done
