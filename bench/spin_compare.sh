#!/usr/bin/env bash
# Wall time of the default d50 = 5 mm job (dem run, both threads) with two GOMP_SPINCOUNT values
# in turns: a short spin against libgomp's own default of 300000 (docs/performance.md, "On a busy
# machine"). Set BUSY=1 to run a busy loop beside the jobs (another process holding a core).
#   bench/spin_compare.sh [ROUNDS] [SHORT] [LONG]      (defaults 3, 1000, 300000)
# Prints each job's wall time and the median ratio SHORT / LONG of the rounds.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
rounds=${1:-3}
short=${2:-1000}
long=${3:-300000}
source bench/lib/job_bench.sh  # builds dem; $tmp; BUSY=1: a busy loop beside the jobs
echo '{"scene": "earth_pressure"}' > "$tmp/job.json"
: > "$tmp/times.csv"
for r in $(seq "$rounds"); do
  for sc in "$short" "$long"; do
    rm -rf "$tmp/out"
    GOMP_SPINCOUNT=$sc build/server/dem run "$tmp/job.json" --out "$tmp/out" --quiet > /dev/null
    t=$(/usr/bin/python3 -c "import json; print(json.load(open('$tmp/out/summary.json'))['wall_s'])")
    echo "round $r GOMP_SPINCOUNT=$sc: $t s"
    echo "$r,$sc,$t" >> "$tmp/times.csv"
  done
done
/usr/bin/python3 - "$tmp/times.csv" "$short" "$long" <<'PY'
import statistics, sys
path, a, b = sys.argv[1:4]
t = {}
for line in open(path):
    r, sc, w = line.strip().split(",")
    t[(int(r), sc)] = float(w)
rs = sorted({k[0] for k in t})
ratio = [t[(r, a)] / t[(r, b)] for r in rs]
print("wall time GOMP_SPINCOUNT=%s / %s: median %.2f, range %.2f-%.2f over %d rounds"
      % (a, b, statistics.median(ratio), min(ratio), max(ratio), len(rs)))
PY
