#!/usr/bin/env bash
# What each wall/bottom boundary does to K: the default d50 = 5 mm job (seed 1) with each of the
# three boundaries of params.boundary (rough_grains, the default; no_slip and frictional
# planes), both threads, one job at a time; prints a markdown table (docs/validation_notes.md).
#   scripts/boundary_study.sh      (3 jobs: about 1-2 minutes; finished runs in out/boundary/ are reused)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_BOUNDARY_OUT:-out/boundary}"
for b in rough_grains no_slip frictional; do
  study_run "$out" "$b" "{\"scene\": \"earth_pressure\", \"params\": {\"boundary\": \"$b\"}}" 2
done
/usr/bin/python3 scripts/k_curve.py \
  rough_grains="$out/rough_grains" no_slip="$out/no_slip" frictional="$out/frictional"
