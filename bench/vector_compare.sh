#!/usr/bin/env bash
# The vectorised branch-free passes against the per-pair loops with branches, in turns in one
# build (dem_bench_throughput --scalar-loops 1 or 0; the two give the same state to the bit,
# Specialisation.VectorLoopsMatchScalarLoopsToTheBit):
#   bench/vector_compare.sh [ROUNDS] [CASE]     CASE: box3d (default), layer, forced, seed
#     box3d   the dense 3D box of 29,791 grains held by walls (dem_bench_throughput scaling)
#     layer   the one-grain layer of 29,929 grains held by walls
#     forced  the seed scene (d50 = 5 mm) through the general 3D kernel
#     seed    the seed scene through the layer's kernel
# Prints each round and, per thread count, both medians and the median ratio vector / scalar
# (bench/in_turns.py). A build without AVX2 has no vectorised pass: the ratio is then 1.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-3}
case_=${2:-box3d}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem_bench_throughput > /dev/null
b=build/bench/dem_bench_throughput
run() {  # $1: 1 = scalar loops; prints the CSV rows of the case
  case "$case_" in
    box3d) $b scaling --n 30000 --steps 1000 --threads 1,2 --scalar-loops "$1" 2>/dev/null | grep '^box3d,3d+rolling+damping,' ;;
    layer) $b scaling --n 30000 --steps 1000 --threads 1,2 --scalar-loops "$1" 2>/dev/null | grep '^layer,planar+rolling+damping,' ;;
    forced) $b scene --d50 0.005 --steps 3000 --threads 1 --scalar-loops "$1" 2>/dev/null | grep '(forced)' ;;
    seed) $b scene --d50 0.005 --steps 10000 --threads 1,2 --main-only 1 --scalar-loops "$1" 2>/dev/null | tail -n +2 ;;
    *) echo "vector_compare: CASE is box3d, layer, forced or seed" >&2; exit 2 ;;
  esac
}
run 0 > /dev/null  # the seed scene's packing is settled and cached once
out=/tmp/demd_vector_compare.csv
: > "$out"
for r in $(seq "$rounds"); do
  for sc in 1 0; do
    label=$([ "$sc" = 1 ] && echo scalar || echo vector)
    run "$sc" | tee >(sed "s/^/round $r $label: /" >&2) |
      awk -F, -v r="$r" -v l="$label" '{print r "," l "," $4 "," $6 "," $5}' >> "$out"
  done
done
echo "case $case_, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
/usr/bin/python3 bench/in_turns.py "$out" vector scalar
