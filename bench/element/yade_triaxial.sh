#!/usr/bin/env bash
# The dense triaxial test of demd and of YADE 2023.02a on the same compacted sample: demd's
# `triaxial` job (COUNT spheres, the paper's material, compacted frictionless to sigma_3 =
# 100 kPa, sheared at 1/s to AXIAL_STRAIN_END) through `dem run`; its frame at axial strain 0
# (the compacted sample: spheres and the six wall positions of the summary's
# element_test.compaction.walls_m) loaded into YADE (bench/element/yade_triaxial.py:
# TriaxialStressController, the lateral walls at sigma_3, the axial walls at demd's speed, the
# same contact law, time step and inertial density); then a table side by side
# (bench/element/yade_triaxial_compare.py): q/p and the volumetric strain at axial strains
# 0.01 ... , phi_peak, phi_residual, the dilatancy at the peak, wall time and particle-steps/s.
#   bench/element/yade_triaxial.sh [COUNT] [AXIAL_STRAIN_END] [OUT]   (defaults 1000, 0.15,
#   bench/element/out; a few minutes: demd's run, then YADE's on one thread)
# DEMD_COMPACTION_FRICTION_DEG=18: a loose sample (compacted with the grains' own friction, the
# scene's loose state) instead of the dense one (0, frictionless compaction).
# DEMD_YADE_ALPHA_KTW=2: YADE with its default twisting spring (elastic, uncapped) instead of
# none (demd's numerics.twisting false).
# Needs the Debian package yade (apt-get install yade); the tests never use it.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
count=${1:-1000}
eps_end=${2:-0.15}
out=${3:-bench/element/out}
command -v yade > /dev/null || { echo "yade_triaxial: install yade (apt-get install yade)" >&2; exit 1; }
cmake --build build -j2 --target dem > /dev/null
mkdir -p "$out"
out=$(realpath "$out")
/usr/bin/python3 - "$out" "$count" "$eps_end" "${DEMD_COMPACTION_FRICTION_DEG:-0}" <<'PY'
import json, sys
out, count, eps_end, phi_c = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
# dense (compacted frictionless), sigma_3 = 100 kPa, 1/s: the scene's defaults; the rolling cap
# with the smaller radius (YADE's CohFrictPhys); a frame at axial strain 0: the compacted sample
job = {"scene": "triaxial",
       "params": {"count": count, "compaction_friction_deg": phi_c, "sigma_3": 1e5,
                  "axial_strain_end": eps_end},
       "numerics": {"threads": 1, "rolling_limit_radius": "min"},
       "output": {"frames_at": [0], "frame_every": 0}}
json.dump(job, open(out + "/demd_job.json", "w"), indent=1)
PY
rm -rf "$out/demd"
build/server/dem run "$out/demd_job.json" --out "$out/demd" --quiet --no-cache > /dev/null
echo "yade_triaxial: demd done; YADE shears the same sample (one thread)" >&2
/usr/bin/python3 bench/element/yade_triaxial_compare.py setup "$out"
(cd /tmp && yade -j 1 -n -x "$here/bench/element/yade_triaxial.py" "$out/grains.csv" "$out/yade_setup.json" \
  "$out/yade.csv" 2> "$out/yade_stderr.log" | grep YADE_ | tee "$out/yade_stdout.log" >&2)
/usr/bin/python3 bench/element/yade_triaxial_compare.py table "$out"
