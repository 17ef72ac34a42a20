#!/usr/bin/env bash
# Throughput of demd's general 3D step against LIGGGHTS 3.8 (Debian package liggghts) on the same
# 3D box (dem_bench_throughput scaling, case box3d: N equal grains on a lattice held by six walls)
# with the same time step and skin, in turns: demd on 1 and 2 threads, LIGGGHTS on 1 and 2 MPI
# ranks, ROUNDS times; prints both medians and the median ratio per thread count.
#   bench/liggghts/compare3d.sh [STEPS] [ROUNDS] [N]   (default 500 3 30000; SKIP_BUILD=1: use the
#                                                      dem_bench_throughput already in build/)
#   PACKING=FILE bench/liggghts/compare3d.sh STEPS ROUNDS   the packing of FILE instead of the box
#     (N ignored), e.g. the triaxial job's compacted sample: bench/liggghts/triaxial_packing.py
# demd runs with rolling resistance and local damping (row 3d+rolling+damping) and without the
# orientations (--orientations 0, as the jobs run; LIGGGHTS's nve/sphere integrates none).
# LIGGGHTS runs its closest law (box3d_throughput.py, README.md "The 3D box").
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
steps=${1:-500}
rounds=${2:-3}
n=${3:-30000}
command -v liggghts > /dev/null || { echo "compare3d: install LIGGGHTS (apt-get install liggghts)" >&2; exit 1; }
[ "${SKIP_BUILD:-0}" = 1 ] || cmake --build build -j2 --target dem_bench_throughput > /dev/null
b=build/bench/dem_bench_throughput
if [ -n "${PACKING:-}" ]; then
  packing=$PACKING
  demd_args=(--packing3d "$packing")
  label=packing3d
  n=$(grep -c -v '^#' "$packing")
  s=$steps   # (--packing3d times S steps)
else
  packing=/tmp/demd_box3d_$n.csv
  $b scaling --n "$n" --cases box3d --write-packing "$packing" > /dev/null 2>&1
  demd_args=(--cases box3d)
  label=box3d
  # dem_bench_throughput scaling steps S * 2000 / N times for N grains
  s=$(( (steps * n + 1999) / 2000 ))
fi
out=/tmp/demd_liggghts_compare3d.csv
: > "$out"
for round in $(seq "$rounds"); do
  $b scaling --n "$n" --steps "$s" --threads 1,2 "${demd_args[@]}" --orientations 0 2>/dev/null |
    grep "^$label,3d+rolling+damping," | tee >(sed "s/^/round $round demd: /" >&2) |
    awk -F, -v r="$round" '{print r ",demd," $4 "," $6 "," $5}' >> "$out"
  for r in 1 2; do
    /usr/bin/python3 bench/liggghts/box3d_throughput.py "$packing" "$steps" --ranks "$r" | grep LIGGGHTS_RESULT |
      sed "s/^/round=$round /"
  done | tee >(cat >&2) | awk '{for (i = 1; i <= NF; ++i) { split($i, kv, "="); m[kv[1]] = kv[2] }
                                 print m["round"] ",LIGGGHTS," m["ranks"] "," m["particle_steps_per_s"] "," m["contacts_per_grain"]}' \
    >> "$out"
done
echo "$label of $n grains ($packing), $steps steps a run; $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
/usr/bin/python3 bench/in_turns.py "$out" demd LIGGGHTS
