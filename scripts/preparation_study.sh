#!/usr/bin/env bash
# Does a denser preparation give the paper's peak of K (u/h = 0.03, then softening)? Runs the
# d50 = 5 mm seed scene settled with less friction than the default 9 deg (0 deg: the densest
# packing we make), at the slow walls of the accuracy sweep, and prints for each run: e0, the
# fall of the contact number, the largest K averaged over windows of 0.005 in u/h with its u/h,
# the residual K (mean over u/h 0.10-0.15) and the drop from that peak to the residual.
#   scripts/preparation_study.sh      (10 runs on one thread each, two at a time, and one 2 mm run
#                                      on both threads: about 20 minutes;
#                                      finished runs in out/prep/ are reused)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
out=${DEMD_PREP_OUT:-out/prep}
mkdir -p "$out"
run() {  # name, job JSON [threads]; reused when its summary exists for the same job
  if [ -s "$out/$1.sum" ] && [ "$(cat "$out/$1.json" 2>/dev/null)" = "$2" ]; then return 0; fi
  echo "$2" > "$out/$1.json"
  rm -rf "${out:?}/$1"
  build/server/dem run "$out/$1.json" --out "$out/$1" --threads "${3:-1}" --quiet > "$out/$1.sum"
}
job() {  # settle friction [deg], wall velocity [m/s], seed
  echo "{\"scene\": \"earth_pressure\", \"params\": {\"wall_velocity\": $2, \"settle_friction_deg\": $1, \"seed\": $3}, \"numerics\": {\"dt_safety\": 0.8}}"
}
run dense_v0125 "$(job 0 0.0125 1)" &
run dense_s2_v0125 "$(job 0 0.0125 2)" &
wait
run f2_v0125 "$(job 2 0.0125 1)" &
run mid_v0125 "$(job 4 0.0125 1)" &
wait
run dense_v0003 "$(job 0 0.003125 1)" &
run default_v0125 "$(job 9 0.0125 1)" &
wait
run dense_s3_v0125 "$(job 0 0.0125 3)" &
run dense_s4_v0125 "$(job 0 0.0125 4)" &
wait
# the densest packing at d50 = 2 mm (15,600 grains; less scatter between packings), wall
# 0.05 m/s (inertial number 0.0006), both threads: about 5 minutes
# deposition at 1 g instead of 10 g (settle_gravity_factor 1), default and densest settling,
# one thread each
run g1_v0125 '{"scene": "earth_pressure", "params": {"wall_velocity": 0.0125, "settle_friction_deg": 9, "settle_gravity_factor": 1}, "numerics": {"dt_safety": 0.8}}' &
run g1_dense_v0125 '{"scene": "earth_pressure", "params": {"wall_velocity": 0.0125, "settle_friction_deg": 0, "settle_gravity_factor": 1}, "numerics": {"dt_safety": 0.8}}' &
wait
run d2_dense_v05 '{"scene": "earth_pressure", "params": {"d50": 0.002, "count": 15600, "settle_friction_deg": 0, "wall_velocity": 0.05}, "numerics": {"dt_safety": 0.8}}' 2
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
print("| run | d50 [mm] | deposition [g] | settle friction [deg] | wall [m/s] | seed | e0 | contacts fall [%] | peak K (0.005 windows) | at u/h | residual K | drop peak -> residual [%] | K at rest | u/h at 80% of the plateau |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for name in ["default_v0125", "mid_v0125", "f2_v0125", "dense_v0125", "dense_s2_v0125", "dense_s3_v0125",
             "dense_s4_v0125", "dense_v0003", "g1_v0125", "g1_dense_v0125", "d2_dense_v05"]:
    d = os.path.join(out, name)
    job = json.load(open(os.path.join(out, name + ".json")))
    s = json.load(open(os.path.join(d, "summary.json")))
    ser = json.load(open(os.path.join(d, "series.json")))
    c = ser["columns"]; iu, ik = c.index("u_over_h"), c.index("K")
    bins = {}
    for r in ser["rows"]:
        bins.setdefault(int(r[iu] / 0.005), []).append(r[ik])
    mean = {b * 0.005: sum(v) / len(v) for b, v in bins.items() if b * 0.005 < 0.15}
    u_pk = max(mean, key=mean.get)
    res = s["K_residual"]
    p = job["params"]
    # mobilisation: the first u/h where the raw K reaches 80% of its mean over u/h 0.02-0.15
    rows = [r for r in ser["rows"] if r[ik] is not None]
    plateau = [r[ik] for r in rows if 0.02 <= r[iu] <= 0.15]
    target = 0.8 * sum(plateau) / len(plateau)
    u80 = next(r[iu] for r in rows if r[ik] >= target)
    print("| %s | %g | %g | %g | %g | %d | %.3f | %.1f | %.2f | %.3f | %.2f | %.0f | %.2f | %.4f |" % (
        name, 1000 * p.get("d50", 0.005), p.get("settle_gravity_factor", 10), p["settle_friction_deg"], p["wall_velocity"], p.get("seed", 1), s["e0"],
        100 * (1 - s["contacts_end"] / s["contacts_start"]), mean[u_pk], u_pk, res,
        100 * (1 - res / mean[u_pk]), rows[0][ik], u80))
PY
