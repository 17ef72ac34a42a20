#!/usr/bin/env bash
# Regenerates docs/validation.md: runs the seed scene (d50 = 5 mm, the default job, and the
# variants below) with the dem CLI and tabulates them against the paper's values.
#   scripts/validation.sh            (4 runs, two at a time: about 10-15 minutes on 2 cores)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
out=${DEMD_VALIDATION_OUT:-out/validation}
mkdir -p "$out"
run() {  # name, job JSON
  echo "validation: running $1" >&2
  echo "$2" > "$out/$1.json"
  build/server/dem run "$out/$1.json" --out "$out/$1" --threads "${DEMD_THREADS:-1}" --quiet > "$out/$1.summary.json"
  /usr/bin/python3 scripts/figures.py "$out/$1/result.h5" --out "$out/$1/fig" > /dev/null 2>&1 || true
}
# two runs at a time (one engine thread each) on a 2-core machine
run d5_default '{"scene": "earth_pressure"}' &
run d5_frictionless_settle '{"scene": "earth_pressure", "params": {"settle_friction_deg": 0}}' &
wait
run d5_fast '{"scene": "earth_pressure", "numerics": {"preset": "fast"}}' &
run d5_seed2 '{"scene": "earth_pressure", "params": {"seed": 2}}' &
wait
/usr/bin/python3 scripts/validation.py "$out/d5_default" "$out/d5_seed2" "$out/d5_frictionless_settle" \
  "$out/d5_fast" --notes docs/validation_notes.md --out docs/validation.md
