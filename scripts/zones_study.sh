#!/usr/bin/env bash
# Where do the shear zones of the seed scene form, and is the body long enough for the passive
# mechanism? The default d50 = 5 mm job, seeds 1-3, with the body 0.4 m long (the paper's) and,
# seed 1, 0.6 and 0.8 m long (the grain count raised with the length, 3,900 and 5,200, for the
# same height), one job at a time on one thread. Prints, for each run's last frame (u/h = 0.15),
# the zones wherever they form (build/bench/dem_shear_real_frames --zones, core/analysis_zones.h;
# then with the significance bar lowered to 3, to see the weaker candidates), where omega^c is
# largest row by row and how the bottom layer rotates (scripts/omega_rows.py), the K curves, and
# the classical passive wedge's reach against the body's length (scripts/passive_wedge.py), with
# the d50 = 2 and 1 mm runs' figures of docs/validation.md's table (runs 6 and 7).
# DEMD_ZONES_D2=1 adds the default job at d50 = 2 mm (seed 1, two engine threads, about 9 minutes).
#   scripts/zones_study.sh   (5 jobs: about 5 minutes; finished runs in out/zones/ are reused)
set -euo pipefail
. "$(dirname "$0")/lib/study_run.sh"
study_setup "${DEMD_ZONES_OUT:-out/zones}"
cmake --build build -j2 --target dem_shear_real_frames > /dev/null
runs=()
for seed in 1 2 3; do
  study_run "$out" "L0.4_s$seed" "{\"scene\": \"earth_pressure\", \"params\": {\"seed\": $seed}}"
  runs+=("L0.4_s$seed=$out/L0.4_s$seed")
done
study_run "$out" L0.6_s1 '{"scene": "earth_pressure", "params": {"seed": 1, "length": 0.6, "count": 3900}}'
study_run "$out" L0.8_s1 '{"scene": "earth_pressure", "params": {"seed": 1, "length": 0.8, "count": 5200}}'
runs+=("L0.6_s1=$out/L0.6_s1" "L0.8_s1=$out/L0.8_s1")
if [ "${DEMD_ZONES_D2:-0}" = 1 ]; then
  study_run "$out" d2_L0.4_s1 '{"scene": "earth_pressure", "params": {"preset": "d50_2mm", "seed": 1}}' 2
  runs+=("d2_L0.4_s1=$out/d2_L0.4_s1")
fi
dirs=()
for r in "${runs[@]}"; do dirs+=("${r#*=}"); done
build/bench/dem_shear_real_frames --zones "${dirs[@]}"
echo
build/bench/dem_shear_real_frames --zones --min-significance 3 "${dirs[@]}"
echo
/usr/bin/python3 scripts/omega_rows.py "${runs[@]}"
echo
/usr/bin/python3 scripts/k_curve.py --params length,count,seed "${runs[@]}"
echo
/usr/bin/python3 scripts/passive_wedge.py "${runs[@]}" "run6_d2=7.11,8.04,0.165,0.595,0.002" \
  "run7_d1=11.6,12.1,0.166,0.604,0.001"
