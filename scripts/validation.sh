#!/usr/bin/env bash
# Regenerates docs/validation.md: runs the seed scene (d50 = 5 mm, the default job, and the
# variants below) with the dem CLI and tabulates them against the paper's values.
#   scripts/validation.sh   (6 runs: about 25 minutes on 2 cores, DEMD_VALIDATION_D1=1 adds the
#                            1 mm run, about 45 minutes; finished runs are reused
#                            unless DEMD_VALIDATION_FORCE=1)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_VALIDATION_OUT:-out/validation}"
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
# the slowest wall of the accuracy sweep (0.003125 m/s, inertial number 1e-4: the contact fall
# of the paper), about 9 minutes on one thread
run d5_v0003 '{"scene": "earth_pressure", "params": {"wall_velocity": 0.003125}, "numerics": {"dt_safety": 0.8}}'
# d50 = 2 mm (15,600 grains) with the default preset, both threads
run d2_default '{"scene": "earth_pressure", "params": {"preset": "d50_2mm"}}' 2
# d50 = 1 mm (62,600 grains), default preset but the wall at 0.1 m/s (inertial number 0.0006,
# that of the d50 = 2 mm default run), both threads. Not in the default list: on this machine it
# takes about 45 minutes (settling 680 s, push about 13 s per 0.001 of u/h). DEMD_VALIDATION_D1=1
# runs it (an interrupted run continues from its checkpoint: dem run ... --resume); a finished
# result in $out/d1_v01 joins the table either way.
d1_job='{"scene": "earth_pressure", "params": {"preset": "d50_1mm", "wall_velocity": 0.1}}'
if [ "${DEMD_VALIDATION_D1:-0}" = "1" ]; then
  if [ -s "$out/d1_v01/checkpoint.bin" ] && [ ! -s "$out/d1_v01/summary.json" ]; then
    "${DEM:-build/server/dem}" run "$out/d1_v01.json" --out "$out/d1_v01" --threads 2 --quiet --resume \
      > "$out/d1_v01.summary.json"
    /usr/bin/python3 scripts/figures.py "$out/d1_v01/result.h5" --out "$out/d1_v01/fig" > /dev/null 2>&1 || true
  else
    run d1_v01 "$d1_job" 2
  fi
fi
runs=("$out/d5_default" "$out/d5_seed2" "$out/d5_fast" "$out/d5_slow" "$out/d5_v0003" "$out/d2_default")
[ -s "$out/d1_v01/summary.json" ] && runs+=("$out/d1_v01")
/usr/bin/python3 scripts/validation.py "${runs[@]}" --notes docs/validation_notes.md --out docs/validation.md
