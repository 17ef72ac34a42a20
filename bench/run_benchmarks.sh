#!/usr/bin/env bash
# Throughput benchmarks of the engine -> docs/benchmarks_throughput.csv and the table in
# docs/performance.md (between the BEGIN/END markers).
#   bench/run_benchmarks.sh           seed scene d50 = 5 mm (1 and 2 threads) + scaling 1e3..1e6
#                                     (about 3 minutes; the scaling mode times 2000 steps x
#                                     2000 / N, at least 20: 20 steps at 1e6 grains)
#   bench/run_benchmarks.sh --full    also the seed scene at d50 = 2 and 1 mm (long: their settling)
# Figures are medians of 3 repeats; the machine is printed with them. Compare variants within
# one run only: the machine is shared and noisy.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem_bench_throughput > /dev/null
b=build/bench/dem_bench_throughput
csv=docs/benchmarks_throughput.csv
{
  $b scene --d50 0.005 --steps 3000 --threads 1,2
  if [ "${1:-}" = "--full" ]; then
    $b scene --d50 0.002 --steps 500 --threads 1,2 | tail -n +2
    $b scene --d50 0.001 --steps 200 --threads 1,2 | tail -n +2
  fi
  $b scaling --n 1000,10000,100000,1000000 --steps 2000 --threads 1,2 | tail -n +2
} > "$csv"
machine="$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(free -g | awk '/Mem/{print $2}') GiB"
table=$(/usr/bin/python3 - "$csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| case | step variant | grains | threads | contacts/grain | particle-steps/s | bytes/grain |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for r in rows:
    print("| %s | %s | %s | %s | %s | %.3g M | %s |" % (r["case"], r["variant"], r["grains"], r["threads"],
          r["contacts_per_grain"], float(r["particle_steps_per_s"]) / 1e6, r["bytes_per_grain"]))
PY
)
/usr/bin/python3 - docs/performance.md "$machine" "$table" <<'PY'
import sys
path, machine, table = sys.argv[1:4]
text = open(path).read()
a, b = "<!-- BEGIN throughput -->", "<!-- END throughput -->"
block = "%s\nMeasured on %s by `bench/run_benchmarks.sh`:\n\n%s\n%s" % (a, machine, table, b)
i, j = text.index(a), text.index(b) + len(b)
open(path, "w").write(text[:i] + block + text[j:])
PY
echo "benchmarks: wrote $csv and docs/performance.md" >&2
