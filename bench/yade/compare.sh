#!/usr/bin/env bash
# Throughput of demd against YADE 2023.02a on the same settled d50 = 5 mm packing and the same
# time step rule (0.5 x P-wave), in one run on this machine; prints both and the ratio.
#   bench/yade/compare.sh [STEPS]       (needs the Debian package yade: apt-get install yade)
# YADE is installed for this benchmark only; the tests never use it.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
steps=${1:-3000}
command -v yade > /dev/null || { echo "compare: install yade (apt-get install yade)" >&2; exit 1; }
cmake --build build -j2 --target dem_bench_throughput > /dev/null
# demd: settles and caches the packing, then times the push (dt = 0.5 x stable estimate)
build/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --pwave 1 | tee /tmp/demd_compare.csv
packing=$(ls -t /tmp/demd_bench_packing_v3_0.005_*.csv | head -1)
# the same grains in YADE
for t in 1 2; do
  yade -j "$t" -n -x bench/yade/push_throughput.py "$packing" "$steps" 2>/dev/null | grep YADE_RESULT | sed "s/^/threads=$t /"
done | tee /tmp/yade_compare.txt
/usr/bin/python3 - <<'PY'
import csv, re
d = {int(r["threads"]): float(r["particle_steps_per_s"]) for r in csv.DictReader(open("/tmp/demd_compare.csv"))
     if r["variant"] == "planar+rolling+damping"}
for line in open("/tmp/yade_compare.txt"):
    t = int(re.search(r"threads=(\d+)", line).group(1))
    y = float(re.search(r"particle_steps_per_s=([0-9.e+]+)", line).group(1))
    print("threads %d: demd %.3g, YADE %.3g particle-steps/s, ratio %.1f" % (t, d[t], y, d[t] / y))
PY
