#!/usr/bin/env bash
# Wall time of a default job (dem run) with the runner's choice of threads (one or both,
# api/thread_chooser.h) against two threads and one thread fixed, in turns
# (docs/performance.md, "On a busy machine", and "The triaxial job" for SCENE=triaxial). Set
# BUSY=1 to run a busy loop beside the jobs (another process holding a core), SCENE=triaxial
# (or biaxial) for that scene's default job instead of the d50 = 5 mm earth-pressure job.
#   bench/thread_choice.sh [ROUNDS]      (default 1)
# Prints each job's wall time [s], its result (K_max, or the peak friction angle: equal bits, the
# same trajectory) and, for the runner's choice, the steps it ran on each count; before each
# round, the machine's own two-thread figure (dem_bench_thread_cost: each of two threads' time
# for half the arithmetic over half of one thread's time; about 1 where the two cores run
# independently, 2 where they share one)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-1}
source bench/lib/job_bench.sh  # builds dem; $tmp; BUSY=1: a busy loop beside the jobs
source bench/lib/two_cores.sh
scene=${SCENE:-earth_pressure}
echo "{\"scene\": \"$scene\", \"numerics\": {\"threads\": 2}}" > "$tmp/two.json"
echo "{\"scene\": \"$scene\"}" > "$tmp/choice.json"
echo "{\"scene\": \"$scene\", \"numerics\": {\"threads\": 1}}" > "$tmp/one.json"
for r in $(seq "$rounds"); do
  echo "round $r: $(two_cores)"
  for j in two choice one; do
    rm -rf "$tmp/out"
    build/server/dem run "$tmp/$j.json" --out "$tmp/out" --quiet > /dev/null
    /usr/bin/python3 - "$tmp/out/summary.json" "$r" "$j" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
c = s.get("thread_choice")
extra = "" if not c else " (steps on 1 thread %d, on %d threads %d, %d changes)" % (
    c["steps_on_1"], s["threads"], c["steps_on_max"], c["switches"])
res = ("K_max %r" % s["K_max"]) if "K_max" in s else ("phi_peak %r deg" % s["element_test"]["phi_peak_deg"])
print("round %s %-6s wall %.1f s, %s%s" % (sys.argv[2], sys.argv[3], s["wall_s"], res, extra))
PY
  done
done
