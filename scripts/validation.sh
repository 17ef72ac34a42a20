#!/usr/bin/env bash
# Regenerates docs/validation.md: runs the seed scene (d50 = 5 mm, the default job, and the
# variants below) with the dem CLI and tabulates them against the paper's values.
#   scripts/validation.sh   (5 runs: about 15 minutes on 2 cores; finished runs are reused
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
  "${DEM:-build/server/dem}" run "$out/$1.json" --out "$out/$1" --threads "${3:-1}" --quiet > "$out/$1.summary.json"
  /usr/bin/python3 scripts/figures.py "$out/$1/result.h5" --out "$out/$1/fig" > /dev/null 2>&1 || true
}
# two runs at a time (one engine thread each) on a 2-core machine
run d5_default '{"scene": "earth_pressure"}' &
run d5_seed2 '{"scene": "earth_pressure", "params": {"seed": 2}}' &
wait
run d5_fast '{"scene": "earth_pressure", "numerics": {"preset": "fast"}}' &
run d5_slow '{"scene": "earth_pressure", "params": {"wall_velocity": 0.0125}, "numerics": {"dt_safety": 0.8}}' &
wait
# d50 = 2 mm (15,600 grains) with the default preset, both threads
run d2_default '{"scene": "earth_pressure", "params": {"preset": "d50_2mm"}}' 2
# d50 = 1 mm (62,600 grains), default preset but the wall at 0.1 m/s (inertial number 0.0006,
# that of the d50 = 2 mm default run), both threads. Not in the default list: on this machine
# its settling took 680 s and its push about 26 s per 0.001 of u/h (about 70 minutes to 0.15).
# To run it, uncomment the line below and add "$out/d1_v01" to the validation.py call.
# run d1_v01 '{"scene": "earth_pressure", "params": {"preset": "d50_1mm", "wall_velocity": 0.1}}' 2
/usr/bin/python3 scripts/validation.py "$out/d5_default" "$out/d5_seed2" "$out/d5_fast" "$out/d5_slow" \
  "$out/d2_default" --notes docs/validation_notes.md --out docs/validation.md
