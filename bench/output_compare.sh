#!/usr/bin/env bash
# Time to solution and the share of analysis and output of whole earth-pressure jobs, for two
# commits of this repository built side by side (bench/lib/commit_build.sh) and run in turns (the
# machine's speed drifts), with the CLI's default thread count:
#   bench/output_compare.sh OLD NEW [ROUNDS] [PRESET] [SIZE] [LAYER]   e.g. bench/output_compare.sh HEAD~1 HEAD 3 fast
# PRESET is numerics.preset (default fast), SIZE params.preset (default d50_5mm; d50_2mm takes
# about 4 minutes a job with the fast preset), LAYER params.layer (default planar; walls: 3D
# spheres between side walls, on the general 3D step).
# Prints one line per job (round, commit, wall_s, analysis_output_s, result_file_s, fraction,
# K_max), then the median wall time and fraction of each commit. K_max must be the same for both
# when the change touches output only.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
[ $# -ge 2 ] || { echo "usage: bench/output_compare.sh OLD NEW [ROUNDS] [PRESET] [SIZE] [LAYER]" >&2; exit 2; }
rounds=${3:-3}
preset=${4:-fast}
size=${5:-d50_5mm}
layer=${6:-planar}
source bench/lib/commit_build.sh
declare -A dem
for c in "$1" "$2"; do
  commit_build "$c" dem
  dem[$c]=$commit_dir/build/server/dem
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "{\"scene\": \"earth_pressure\", \"params\": {\"preset\": \"$size\", \"layer\": \"$layer\"}, \"numerics\": {\"preset\": \"$preset\"}}" > "$tmp/job.json"
echo "round,commit,wall_s,analysis_output_s,result_file_s,analysis_output_fraction,K_max"
for r in $(seq "$rounds"); do
  for c in "$1" "$2"; do
    rm -rf "$tmp/out"
    "${dem[$c]}" run "$tmp/job.json" --out "$tmp/out" --quiet > /dev/null
    /usr/bin/python3 - "$tmp/out/summary.json" "$r" "$c" <<'PY' | tee -a "$tmp/rows.csv"
import json, sys
s = json.load(open(sys.argv[1]))
t = s["timing_s"]
print("%s,%s,%.2f,%.3f,%.3f,%.4f,%.17g" % (sys.argv[2], sys.argv[3], t["total"], t["analysis_output"],
      t["result_file"], s["analysis_output_fraction"], s["K_max"]))
PY
  done
done
/usr/bin/python3 - "$tmp/rows.csv" "$1" "$2" <<'PY'
import statistics, sys
rows = [l.strip().split(",") for l in open(sys.argv[1])]
for c in sys.argv[2:]:
    mine = [r for r in rows if r[1] == c]
    print("%s: median total %.2f s, median analysis/output fraction %.4f (range %.4f-%.4f), K_max %s" % (
        c, statistics.median(float(r[2]) for r in mine), statistics.median(float(r[5]) for r in mine),
        min(float(r[5]) for r in mine), max(float(r[5]) for r in mine), sorted({r[6] for r in mine})))
PY
