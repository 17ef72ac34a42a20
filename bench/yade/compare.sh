#!/usr/bin/env bash
# Throughput of demd against YADE 2023.02a on the same settled d50 = 5 mm packing and the same
# time step rule (0.5 x P-wave), in one run on this machine; prints both and the ratio.
#   bench/yade/compare.sh [STEPS] [ROUNDS]   (needs the Debian package yade: apt-get install yade)
# YADE is installed for this benchmark only; the tests never use it.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
steps=${1:-3000}
rounds=${2:-3}
command -v yade > /dev/null || { echo "compare: install yade (apt-get install yade)" >&2; exit 1; }
cmake --build build -j2 --target dem_bench_throughput > /dev/null
# the cores of this machine change speed over minutes (bench/core_speeds.sh): demd and YADE are
# run in turns, ROUNDS times, and each round's ratio is taken; the medians are printed
: > /tmp/demd_compare.csv
: > /tmp/yade_compare.txt
for r in $(seq "$rounds"); do
  # demd: settles and caches the packing (first round only), then times the push (dt = 0.5 x
  # the P-wave estimate)
  build/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --pwave 1 --main-only 1 |
    tail -n +2 | sed "s/^/$r,/" | tee -a /tmp/demd_compare.csv
  packing=$(ls -t /tmp/demd_bench_packing_v3_0.005_*.csv | head -1)
  # the same grains in YADE
  for t in 1 2; do
    yade -j "$t" -n -x bench/yade/push_throughput.py "$packing" "$steps" 2>/dev/null | grep YADE_RESULT |
      sed "s/^/round=$r threads=$t /"
  done | tee -a /tmp/yade_compare.txt
done
/usr/bin/python3 - <<'PY'
import re, statistics
d = {}
for line in open("/tmp/demd_compare.csv"):
    f = line.strip().split(",")
    if f[2] == "planar+rolling+damping":
        d[(int(f[0]), int(f[4]))] = float(f[6])
rows = {}
for line in open("/tmp/yade_compare.txt"):
    r = int(re.search(r"round=(\d+)", line).group(1))
    t = int(re.search(r"threads=(\d+)", line).group(1))
    y = float(re.search(r"particle_steps_per_s=([0-9.e+]+)", line).group(1))
    rows.setdefault(t, []).append((d[(r, t)], y, d[(r, t)] / y))
for t, v in sorted(rows.items()):
    print("threads %d: demd %.3g, YADE %.3g particle-steps/s (medians of %d rounds); ratio median %.1f, range %.1f-%.1f"
          % (t, statistics.median(x[0] for x in v), statistics.median(x[1] for x in v), len(v),
             statistics.median(x[2] for x in v), min(x[2] for x in v), max(x[2] for x in v)))
PY
