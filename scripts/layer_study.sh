#!/usr/bin/env bash
# Does the one-grain layer's freedom out of its plane make the paper's peak? The default
# d50 = 5 mm job (seeds 1 and 2) as a planar layer (centres in one plane, the default) and as 3D
# spheres between two smooth side walls 1.5 d50 apart (params.layer "walls", the general 3D
# step). Two jobs at a time on one thread each; prints the shape of each K curve
# (scripts/k_curve.py) for docs/validation_notes.md.
#   scripts/layer_study.sh      (4 jobs: about 5 minutes; finished runs in out/layer/ are reused)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_LAYER_OUT:-out/layer}"
runs=()
for layer in planar walls; do
  for sd in 1 2; do
    study_run "$out" "${layer}_s$sd" "{\"scene\": \"earth_pressure\", \"params\": {\"layer\": \"$layer\", \"seed\": $sd}}" &
    runs+=("${layer}_s$sd=$out/${layer}_s$sd")
  done
  wait
done
/usr/bin/python3 scripts/k_curve.py --params layer,seed "${runs[@]}"
