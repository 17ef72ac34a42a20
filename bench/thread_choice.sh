#!/usr/bin/env bash
# Wall time of the default d50 = 5 mm job (dem run) with the runner's choice of threads (one or
# both, api/thread_chooser.h) against two threads and one thread fixed, in turns
# (docs/performance.md, "On a busy machine"). Set BUSY=1 to run a busy loop beside the jobs
# (another process holding a core).
#   bench/thread_choice.sh [ROUNDS]      (default 1)
# Prints each job's wall time [s] and, for the runner's choice, the steps it ran on each count.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-1}
source bench/lib/job_bench.sh  # builds dem; $tmp; BUSY=1: a busy loop beside the jobs
echo '{"scene": "earth_pressure", "numerics": {"threads": 2}}' > "$tmp/two.json"
echo '{"scene": "earth_pressure"}' > "$tmp/choice.json"
echo '{"scene": "earth_pressure", "numerics": {"threads": 1}}' > "$tmp/one.json"
for r in $(seq "$rounds"); do
  for j in two choice one; do
    rm -rf "$tmp/out"
    build/server/dem run "$tmp/$j.json" --out "$tmp/out" --quiet > /dev/null
    /usr/bin/python3 - "$tmp/out/summary.json" "$r" "$j" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
c = s.get("thread_choice")
extra = "" if not c else " (steps on 1 thread %d, on %d threads %d, %d changes)" % (
    c["steps_on_1"], s["threads"], c["steps_on_max"], c["switches"])
print("round %s %-6s wall %.1f s, K_max %r%s" % (sys.argv[2], sys.argv[3], s["wall_s"], s["K_max"], extra))
PY
  done
done
