#!/usr/bin/env bash
# Throughput of the seed scene's push (d50 = 5 mm, dense phase) built for the build machine
# (-DDEMD_NATIVE=ON, the default: the vectorised loops of core/simulation.cc at the CPU's width)
# against the portable x86-64 baseline build (-DDEMD_NATIVE=OFF), in turns.
#   bench/isa_compare.sh [ROUNDS] [STEPS]
# Prints each round and the median ratio native / portable for 1 and 2 threads.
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
      tail -n +2 | sed "s|^|$r,$b,|" | tee -a "$out"
  done
done
/usr/bin/python3 - "$out" <<'PY'
import statistics, sys
v = {}
for line in open(sys.argv[1]):
    f = line.strip().split(",")
    v[(int(f[0]), f[1], int(f[5]))] = float(f[7])
for t in (1, 2):
    rs = sorted({k[0] for k in v if k[2] == t})
    nat = [v[(r, "build", t)] for r in rs]
    por = [v[(r, "build-portable", t)] for r in rs]
    ratio = [a / b for a, b in zip(nat, por)]
    print("threads %d: native %.3g, portable %.3g particle-steps/s (medians of %d rounds); "
          "ratio median %.2f, range %.2f-%.2f" % (t, statistics.median(nat), statistics.median(por),
          len(rs), statistics.median(ratio), min(ratio), max(ratio)))
PY
