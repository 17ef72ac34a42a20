#!/usr/bin/env bash
# Throughput of the seed scene's push (d50 = 5 mm, dense phase) of two commits of this
# repository, built side by side (git worktrees under /tmp) and run in turns, since the machine's
# speed drifts by more than most changes gain.
#   bench/commit_compare.sh OLD NEW [ROUNDS] [STEPS]     e.g. bench/commit_compare.sh HEAD~1 HEAD 4
# Prints each round and the median ratio NEW / OLD for 1 and 2 threads. Each commit is built in
# Release with its own CMake defaults; its benchmark uses its own defaults too (a commit that
# changes the push's skin is measured with it).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
[ $# -ge 2 ] || { echo "usage: bench/commit_compare.sh OLD NEW [ROUNDS] [STEPS]" >&2; exit 2; }
rounds=${3:-4}
steps=${4:-10000}
declare -A dir
for c in "$1" "$2"; do
  sha=$(git rev-parse --short "$c")
  d=/tmp/demd_commit_$sha
  [ -d "$d" ] || git worktree add --detach "$d" "$sha" > /dev/null 2>&1
  cmake -S "$d" -B "$d/build" -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build "$d/build" -j2 --target dem_bench_throughput > /dev/null
  dir[$c]=$d
done
out=/tmp/demd_commit_compare.csv
: > "$out"
for r in $(seq "$rounds"); do
  for c in "$1" "$2"; do
    "${dir[$c]}"/build/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --main-only 1 2>/dev/null |
      tail -n +2 | sed "s|^|$r,$c,|" | tee -a "$out"
  done
done
/usr/bin/python3 - "$out" "$1" "$2" <<'PY'
import statistics, sys
path, old, new = sys.argv[1:4]
v = {}
for line in open(path):
    f = line.strip().split(",")
    v[(int(f[0]), f[1], int(f[5]))] = float(f[7])
for t in (1, 2):
    rs = sorted({k[0] for k in v if k[2] == t})
    a = [v[(r, old, t)] for r in rs]
    b = [v[(r, new, t)] for r in rs]
    ratio = [y / x for x, y in zip(a, b)]
    print("threads %d: %s %.3g, %s %.3g particle-steps/s (medians of %d rounds); ratio %s / %s median %.2f, range %.2f-%.2f"
          % (t, old, statistics.median(a), new, statistics.median(b), len(rs), new, old,
             statistics.median(ratio), min(ratio), max(ratio)))
PY
