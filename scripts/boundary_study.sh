#!/usr/bin/env bash
# What each wall/bottom boundary does to K: the default d50 = 5 mm job (seed 1) with each of the
# three boundaries of params.boundary (rough_grains, the default; no_slip and frictional
# planes), both threads, one job at a time; prints a markdown table (docs/validation_notes.md).
#   scripts/boundary_study.sh      (3 jobs: about 1-2 minutes; finished runs in out/boundary/ are reused)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
out=${DEMD_BOUNDARY_OUT:-out/boundary}
mkdir -p "$out"
for b in rough_grains no_slip frictional; do
  job="{\"scene\": \"earth_pressure\", \"params\": {\"boundary\": \"$b\"}}"
  if { [ -s "$out/$b/summary.json" ] || [ -s "$out/$b.err" ]; } && [ "$(cat "$out/$b.json" 2>/dev/null)" = "$job" ]; then
    continue
  fi
  echo "$job" > "$out/$b.json"
  rm -rf "${out:?}/$b" "$out/$b.err"
  # a run the stability guard stops is reported, not fatal: its message goes into the table
  build/server/dem run "$out/$b.json" --out "$out/$b" --quiet > /dev/null 2> "$out/$b.log" ||
    mv "$out/$b.log" "$out/$b.err"
  rm -f "$out/$b.log"
done
/usr/bin/python3 scripts/k_curve.py \
  rough_grains="$out/rough_grains" no_slip="$out/no_slip" frictional="$out/frictional"
