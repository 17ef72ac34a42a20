#!/usr/bin/env bash
# Throughput of the seed scene's push (d50 = 5 mm, dense phase) of two commits of this
# repository, built side by side (git worktrees under /tmp) and run in turns, since the machine's
# speed drifts by more than most changes gain.
#   bench/commit_compare.sh OLD NEW [ROUNDS] [STEPS]     e.g. bench/commit_compare.sh HEAD~1 HEAD 4
# Prints each round and the median ratio NEW / OLD for 1 and 2 threads (bench/in_turns.py). Each commit is built in
# Release with its own CMake defaults; its benchmark uses its own defaults too (a commit that
# changes the push's skin is measured with it).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
[ $# -ge 2 ] || { echo "usage: bench/commit_compare.sh OLD NEW [ROUNDS] [STEPS]" >&2; exit 2; }
rounds=${3:-4}
steps=${4:-10000}
declare -A dir label
label[$1]=old
label[$2]=new
[ "$(git rev-parse "$1")" != "$(git rev-parse "$2")" ] || { echo "commit_compare: OLD and NEW are the same commit" >&2; exit 2; }
source bench/lib/commit_build.sh
for c in "$1" "$2"; do
  commit_build "$c" dem_bench_throughput
  dir[$c]=$commit_dir
done
out=/tmp/demd_commit_compare.csv
: > "$out"
for r in $(seq "$rounds"); do
  for c in "$1" "$2"; do
    "${dir[$c]}"/build/bench/dem_bench_throughput scene --d50 0.005 --steps "$steps" --threads 1,2 --main-only 1 2>/dev/null |
      tail -n +2 | tee >(cat >&2) | awk -F, -v r="$r" -v l="${label[$c]}" '{print r "," l "," $4 "," $6 "," $5}' >> "$out"
  done
done
echo "old = $1 ($(git rev-parse --short "$1")), new = $2 ($(git rev-parse --short "$2"))"
/usr/bin/python3 bench/in_turns.py "$out" new old
