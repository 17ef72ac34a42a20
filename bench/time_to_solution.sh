#!/usr/bin/env bash
# Time to solution of whole earth-pressure jobs (generation, settling, trimming, push to
# u/h = 0.15, analysis and the result file), one job at a time with the CLI's default thread
# count (all cores), for the accuracy presets at d50 = 5 mm:
#   bench/time_to_solution.sh [PRESET ...]     (default: fast default; about 1.5 minutes)
# Prints one line per job: preset, wall_s (summary.json), steps, particle-steps/s, K_max,
# residual K, and where the time went (timing_s: settling, push, analysis and output inside the
# run, result file; the analysis/output fraction of the total). Run it on a quiet machine.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(fast default)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "preset,wall_s,steps,particle_steps_per_s,threads,K_max,K_residual,settle_s,push_s,analysis_output_s,result_file_s,analysis_output_fraction"
for p in "${presets[@]}"; do
  echo "{\"scene\": \"earth_pressure\", \"numerics\": {\"preset\": \"$p\"}}" > "$tmp/$p.json"
  build/server/dem run "$tmp/$p.json" --out "$tmp/$p" --quiet > /dev/null
  /usr/bin/python3 - "$tmp/$p/summary.json" "$p" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
t = s["timing_s"]
print("%s,%.1f,%d,%.3g,%s,%.3g,%.3g,%.1f,%.1f,%.2f,%.2f,%.3f" % (sys.argv[2], s["wall_s"], s["steps"],
      s["particle_steps_per_s"], s.get("threads", ""), s["K_max"], s["K_residual"], t["settle"], t["push"],
      t["analysis_output"], t["result_file"], s["analysis_output_fraction"]))
PY
done
