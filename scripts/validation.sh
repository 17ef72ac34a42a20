#!/usr/bin/env bash
# Regenerates docs/validation.md: runs the seed scene (d50 = 5 mm, the default job, and the
# variants below) with the dem CLI and tabulates them against the paper's values.
#   scripts/validation.sh   (5 runs: about 15-25 minutes on 2 cores; finished runs are reused
#                            unless DEMD_VALIDATION_FORCE=1)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
out=${DEMD_VALIDATION_OUT:-out/validation}
mkdir -p "$out"
run() {  # name, job JSON [threads]; a run whose result exists is reused unless DEMD_VALIDATION_FORCE=1
  if [ -s "$out/$1/summary.json" ] && [ "${DEMD_VALIDATION_FORCE:-0}" != "1" ] && [ "$(cat "$out/$1.json" 2>/dev/null)" = "$2" ]; then
    echo "validation: reusing $out/$1" >&2
    return 0
  fi
  echo "validation: running $1" >&2
  echo "$2" > "$out/$1.json"
  rm -rf "$out/$1"
  build/server/dem run "$out/$1.json" --out "$out/$1" --threads "${3:-1}" --quiet > "$out/$1.summary.json"
  /usr/bin/python3 scripts/figures.py "$out/$1/result.h5" --out "$out/$1/fig" > /dev/null 2>&1 || true
}
# two runs at a time (one engine thread each) on a 2-core machine
run d5_default '{"scene": "earth_pressure"}' &
run d5_frictionless_settle '{"scene": "earth_pressure", "params": {"settle_friction_deg": 0}}' &
wait
run d5_fast '{"scene": "earth_pressure", "numerics": {"preset": "fast"}}' &
run d5_seed2 '{"scene": "earth_pressure", "params": {"seed": 2}}' &
wait
# d50 = 2 mm (15,600 grains) with the fast preset, both threads (about 10 minutes)
run d2_fast '{"scene": "earth_pressure", "params": {"preset": "d50_2mm"}, "numerics": {"preset": "fast"}}' 2
/usr/bin/python3 scripts/validation.py "$out/d5_default" "$out/d5_seed2" "$out/d5_frictionless_settle" \
  "$out/d5_fast" "$out/d2_fast" --notes docs/validation_notes.md --out docs/validation.md
