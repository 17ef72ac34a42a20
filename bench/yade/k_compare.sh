#!/usr/bin/env bash
# K against u/h of demd and of YADE 2023.02a (the code the paper used) pushing the same settled
# d50 = 5 mm packing with the same contact law, time step and wall motion: does YADE give the
# paper's peak at u/h = 0.03 where demd gives none? Prints the table of bench/yade/k_compare.py
# and writes OUT/k_compare.{md,png}.
#   bench/yade/k_compare.sh [U_OVER_H_END] [WALL_VELOCITY] [OUT] [SOURCE]   (defaults 0.15, 0.05,
#   bench/yade/out; about 10 minutes for the default, YADE's push on one thread beside demd's)
# SOURCE: the settled free grains to push instead of the benchmark's packing, a result file
# (its first frame, e.g. out/validation/d5_default/result.h5: the default job's own packing) or
# a CSV x,y,z,r; the scene's boundary grains are placed around them.
# Needs the Debian package yade (apt-get install yade); the tests never use it.
# The packing is dem_bench_throughput's cache (settled by demd, with its boundary grains, as in
# bench/yade/compare.sh). demd starts from its free grains (params.packing: the scene places the
# same boundary grains around them) and re-settles them for 200 steps; YADE runs 2000 steps with
# the paper's law before the wall moves. Both: dt = 0.5 x the P-wave estimate, the rolling cap
# with the smaller radius (YADE's; numerics.rolling_limit_radius "min"), the wall accelerated
# over u/h = 0.002 (params.wall_ramp), the far end smooth.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
u_end=${1:-0.15}
v=${2:-0.05}
out=${3:-bench/yade/out}
command -v yade > /dev/null || { echo "k_compare: install yade (apt-get install yade)" >&2; exit 1; }
cmake --build build -j2 --target dem dem_bench_throughput > /dev/null
mkdir -p "$out"
if [ $# -ge 4 ]; then
  packing="$out/grains.csv"
  build/bench/dem_bench_throughput scene --d50 0.005 --packing "$4" --write-packing "$packing" > /dev/null
else
  packing=/tmp/demd_bench_packing_v3_0.005_2600.csv
  [ -s "$packing" ] || build/bench/dem_bench_throughput scene --d50 0.005 --steps 10 --threads 1 --main-only 1 > /dev/null
fi
/usr/bin/python3 - "$packing" "$out" "$u_end" "$v" <<'PY'
import json, sys
packing, out, u_end, v = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
rows = [l.strip().split(",") for l in open(packing) if l.strip()]
with open(out + "/free_grains.csv", "w") as f:
    f.write("x,y,z,r\n")
    for x, y, r, kind in rows:
        if kind == "0":
            f.write("%s,%s,0,%s\n" % (x, y, r))
r_min = min(float(r[2]) for r in rows)
dt = 0.5 * r_min / (0.3e9 / 2600) ** 0.5  # YADE's PWaveTimeStep: min R / sqrt(E / rho)
job = {"scene": "earth_pressure",
       "params": {"packing": out + "/free_grains.csv", "wall_velocity": v, "u_over_h_end": u_end,
                  "wall_ramp": 0.002, "settle_max_time": 1e-6, "settle_friction_deg": 18,
                  "trim_to_height": False},
       "numerics": {"dt": dt, "rolling_limit_radius": "min", "threads": 1},
       "output": {"frames_at": [], "frame_every": 0}}
json.dump(job, open(out + "/demd_job.json", "w"), indent=1)
PY
rm -rf "$out/demd"
build/server/dem run "$out/demd_job.json" --out "$out/demd" --quiet > "$out/demd_summary.json"
packing_abs=$(realpath "$packing")
out_abs=$(realpath "$out")
(cd /tmp && yade -j 1 -n -x "$here/bench/yade/k_curve.py" "$packing_abs" "$u_end" "$v" "$out_abs/yade.csv" 0.002 2> /dev/null |
  grep YADE_KCURVE)
/usr/bin/python3 bench/yade/k_compare.py "$out/k_compare" demd="$out/demd/series.json" YADE="$out/yade.csv"
