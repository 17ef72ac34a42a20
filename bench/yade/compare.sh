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
for r in $(seq "$rounds"); do
  # demd: settles and caches the packing (first round only), then times the push (dt = 0.5 x
  # the P-wave estimate)
  build/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --pwave 1 --main-only 1 |
    tail -n +2 | tee >(cat >&2) | awk -F, -v r="$r" '$2 == "planar+rolling+damping" {print r ",demd," $4 "," $6}' \
    >> /tmp/demd_compare.csv
  packing=$(ls -t /tmp/demd_bench_packing_v3_0.005_*.csv | head -1)
  # the same grains in YADE
  for t in 1 2; do
    yade -j "$t" -n -x bench/yade/push_throughput.py "$packing" "$steps" 2>/dev/null | grep YADE_RESULT |
      sed "s/^/round=$r threads=$t /"
  done | tee >(cat >&2) | awk '{for (i = 1; i <= NF; ++i) { split($i, kv, "="); m[kv[1]] = kv[2] }
                                 print m["round"] ",YADE," m["threads"] "," m["particle_steps_per_s"]}' \
    >> /tmp/demd_compare.csv
done
# (no contacts per grain: YADE's count includes the sphere-box contacts and those between fixed
# grains, which demd's leaves out)
/usr/bin/python3 bench/in_turns.py /tmp/demd_compare.csv demd YADE
