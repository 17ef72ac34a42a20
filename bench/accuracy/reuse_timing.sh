#!/usr/bin/env bash
# reuse_timing.sh [D50_MM] [THREADS]: what a reused settled packing saves (api/prepared_cache.h).
# Runs the default earth-pressure job at the accuracy preset `default` with an empty cache (it
# settles and stores its packing), then the presets `fast` and `reference` (the same settling:
# they start from it), and prints each run's settling and total wall time and whether it reused.
#   bench/accuracy/reuse_timing.sh          d50 = 5 mm, 2 threads
#   bench/accuracy/reuse_timing.sh 2 2      d50 = 2 mm
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
d50="${1:-5}"
threads="${2:-2}"
dem="$here/build/server/dem"
[ -x "$dem" ] || { echo "build first: cmake --build build (no $dem)"; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export DEMD_CACHE_DIR="$tmp/cache"
printf '%-10s %-7s %10s %10s %10s %8s\n' preset reused settle_s push_s total_s K_max
for preset in default fast reference; do
  printf '{"scene":"earth_pressure","params":{"preset":"d50_%smm"},"numerics":{"preset":"%s"}}' \
    "$d50" "$preset" > "$tmp/$preset.json"
  "$dem" run "$tmp/$preset.json" --out "$tmp/$preset" --threads "$threads" --quiet > "$tmp/$preset.out"
  /usr/bin/python3 - "$tmp/$preset.out" "$preset" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
t = s["timing_s"]
print("%-10s %-7s %10.1f %10.1f %10.1f %8.3f" % (sys.argv[2], s["settled_packing"]["reused"],
      t.get("settle", 0.0), t.get("push", 0.0), t["total"], s["K_max"]))
PY
done
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
