#!/usr/bin/env bash
# Does a denser preparation give the paper's peak of K (u/h = 0.03, then softening)? Runs the
# d50 = 5 mm seed scene settled with less friction than the default 9 deg (0 deg: the densest
# packing we make), at the slow walls of the accuracy sweep, and prints the shape of each run's
# K curve (scripts/k_curve.py: e0, K at rest, how fast K is mobilised, the largest K averaged
# over windows of 0.005 in u/h, the residual K, the fall of the contact number).
#   scripts/preparation_study.sh      (10 runs on one thread each, two at a time, and one 2 mm run
#                                      on both threads: about 20 minutes;
#                                      finished runs in out/prep/ are reused)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_PREP_OUT:-out/prep}"
run() { study_run "$out" "$@"; }  # name, job JSON [threads]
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
runs=()
for name in default_v0125 mid_v0125 f2_v0125 dense_v0125 dense_s2_v0125 dense_s3_v0125 dense_s4_v0125 \
            dense_v0003 g1_v0125 g1_dense_v0125 d2_dense_v05; do
  runs+=("$name=$out/$name")
done
/usr/bin/python3 scripts/k_curve.py --params d50,settle_gravity_factor,settle_friction_deg,wall_velocity,seed "${runs[@]}"
