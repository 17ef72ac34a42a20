#!/usr/bin/env bash
# Does an earlier form of YADE's contact moment law give the paper's peak of K at u/h = 0.03?
# The default d50 = 5 mm job (the `default` preset) with each numerics.rolling_law (incremental:
# eqs. 5-6, the default; elastic: M = -K_r theta, no cap; total: M = clamp(-K_r theta, M_max),
# not irreversible; docs/physics.md), seeds 1-3, one job at a time on one thread; prints the
# shape of each K curve (scripts/k_curve.py). The three laws settle the same packing per seed
# (K_r = 0 while settling).
#   scripts/rolling_law_study.sh   (9 jobs: about 8 minutes; finished runs in out/rolling_law/ are reused)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_ROLLING_LAW_OUT:-out/rolling_law}"
runs=()
for seed in 1 2 3; do
  for law in incremental elastic total; do
    name="${law}_s$seed"
    study_run "$out" "$name" "{\"scene\": \"earth_pressure\", \"params\": {\"seed\": $seed}, \"numerics\": {\"rolling_law\": \"$law\"}}"
    runs+=("$name=$out/$name")
  done
done
/usr/bin/python3 scripts/k_curve.py --params rolling_law,seed "${runs[@]}"
