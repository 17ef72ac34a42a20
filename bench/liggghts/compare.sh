#!/usr/bin/env bash
# Throughput of demd against LIGGGHTS 3.8 (Debian package liggghts) on the same settled d50 = 5 mm
# packing and the same time step (0.5 x P-wave estimate), in one run on this machine; prints both
# and the ratios, demd on 1 and 2 threads against LIGGGHTS on 1 and 2 MPI ranks.
#   bench/liggghts/compare.sh [STEPS] [ROUNDS]   (needs apt-get install liggghts; SKIP_BUILD=1: use the
#                                           dem_bench_throughput already in build/)
# LIGGGHTS runs a SIMPLIFIED law, not demd's (bench/liggghts/README.md):
#   - constant stiffness (hooke/stiffness): k_n = E_c d50/2, k_t = 0.3 k_n for every pair, where
#     demd has K_n = E_c 2RaRb/(Ra+Rb) per pair;
#   - its own rolling model (epsd2: k_r = k_t reff^2, cap 0.8 reff |F_n|, reff = RaRb/(Ra+Rb)),
#     where demd has K_r = 0.7 K_s RaRb, cap 0.4 (Ra+Rb)/2 |F_n|;
#   - no Cundall local damping (LIGGGHTS has none); a viscous normal damping (0.1 of critical) instead;
#   - nothing blocks the out-of-plane motion: every force lies in the x-y plane, so z, v_z and the
#     x/y spins stay exactly 0 (the run prints their maxima);
#   - the wall is its column of moving grains only, without the plane behind it.
# LIGGGHTS is installed for this benchmark only; the tests never use it.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
steps=${1:-3000}
command -v liggghts > /dev/null || { echo "compare: install LIGGGHTS (apt-get install liggghts)" >&2; exit 1; }
command -v mpirun > /dev/null || { echo "compare: install Open MPI (apt-get install openmpi-bin)" >&2; exit 1; }
[ "${SKIP_BUILD:-0}" = 1 ] || cmake --build build -j2 --target dem_bench_throughput > /dev/null
# demd: settles and caches the packing if it is not cached yet, then times the push
# the cores of this machine change speed over minutes (bench/core_speeds.sh): demd and LIGGGHTS
# run in turns, ROUNDS times (second argument, default 3), each round's ratio taken, medians printed
rounds=${2:-3}
: > /tmp/demd_liggghts_compare.csv
for round in $(seq "$rounds"); do
  build/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --pwave 1 --main-only 1 |
    tail -n +2 | tee >(cat >&2) | awk -F, -v r="$round" '$2 == "planar+rolling+damping" {print r ",demd," $4 "," $6 "," $5}' \
    >> /tmp/demd_liggghts_compare.csv
  packing=/tmp/demd_bench_packing_v3_0.005_2600.csv
  [ -f "$packing" ] || packing=$(ls -t /tmp/demd_bench_packing_v3_0.005_*.csv | head -1)
  # the same grains in LIGGGHTS, one run at a time (its ranks in the threads column)
  for r in 1 2; do
    /usr/bin/python3 bench/liggghts/push_throughput.py "$packing" "$steps" --ranks "$r" | grep LIGGGHTS_RESULT |
      sed "s/^/round=$round /"
  done | tee >(cat >&2) | awk '{for (i = 1; i <= NF; ++i) { split($i, kv, "="); m[kv[1]] = kv[2] }
                                 print m["round"] ",LIGGGHTS," m["ranks"] "," m["particle_steps_per_s"] "," m["contacts_per_grain"]}' \
    >> /tmp/demd_liggghts_compare.csv
done
/usr/bin/python3 bench/in_turns.py /tmp/demd_liggghts_compare.csv demd LIGGGHTS
