#!/usr/bin/env bash
# Throughput of the seed scene's push (d50 = 5 mm, dense phase) built for the build machine
# (-DDEMD_NATIVE=ON, the default: the vectorised loops of core/simulation.cc at the CPU's width)
# against the portable x86-64 baseline build (-DDEMD_NATIVE=OFF), in turns.
#   bench/isa_compare.sh [ROUNDS] [STEPS]
# Prints each round and the median ratio native (build) / portable (build-portable) for 1 and 2
# threads (bench/in_turns.py).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-3}
steps=${2:-3000}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDEMD_NATIVE=ON > /dev/null
cmake --build build -j2 --target dem_bench_throughput > /dev/null
cmake -S . -B build-portable -DCMAKE_BUILD_TYPE=Release -DDEMD_NATIVE=OFF > /dev/null
cmake --build build-portable -j2 --target dem_bench_throughput > /dev/null
out=/tmp/demd_isa_compare.csv
: > "$out"
for r in $(seq "$rounds"); do
  for b in build build-portable; do
    "$b"/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --main-only 1 2>/dev/null |
      tail -n +2 | tee >(cat >&2) | awk -F, -v r="$r" -v l="$b" '{print r "," l "," $4 "," $6 "," $5}' >> "$out"
  done
done
/usr/bin/python3 bench/in_turns.py "$out" build build-portable
