#!/usr/bin/env bash
# Does the contact stiffness set how fast K is mobilised? The default d50 = 5 mm job (seed 1)
# with the paper's E_c = 0.3 GPa and with contacts 10 and 100 times softer; then the softer two
# with the densest packing (settled without friction), seeds 1-4. Two jobs at a time on one
# thread each; prints the shape of each K curve (scripts/k_curve.py).
#   scripts/stiffness_study.sh      (11 jobs: about 1.5 minutes; finished runs in out/stiffness/ are reused)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_STIFFNESS_OUT:-out/stiffness}"
run() {  # name, E_c [Pa] [seed settle_friction_deg]
  local job="{\"scene\": \"earth_pressure\", \"params\": {\"material\": {\"E_c\": $2}}}"
  [ $# -lt 4 ] || job="{\"scene\": \"earth_pressure\", \"params\": {\"seed\": $3, \"settle_friction_deg\": $4, \"material\": {\"E_c\": $2}}}"
  study_run "$out" "$1" "$job"
}
run E_0.3GPa 0.3e9 &
run E_0.03GPa 0.03e9 &
wait
run E_0.003GPa 0.003e9 &
runs=("E_0.3GPa=$out/E_0.3GPa" "E_0.03GPa=$out/E_0.03GPa" "E_0.003GPa=$out/E_0.003GPa")
for e in 0.03 0.003; do
  for sd in 1 2 3 4; do
    run "dense_E_${e}GPa_s$sd" "${e}e9" "$sd" 0 &
    [ $((sd % 2)) = 0 ] && wait
    runs+=("dense_E_${e}GPa_s$sd=$out/dense_E_${e}GPa_s$sd")
  done
done
wait
/usr/bin/python3 scripts/k_curve.py --params E_c,seed,settle_friction_deg "${runs[@]}"
