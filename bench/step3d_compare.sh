#!/usr/bin/env bash
# The general 3D step of another commit (OLD, e.g. main before a change) against this tree's, in
# turns, on the dense 3D box held by walls (the box3d case of dem_bench_throughput scaling):
#   bench/step3d_compare.sh OLD [ROUNDS] [N]      e.g. bench/step3d_compare.sh e641569 5 30000
#   BENCH_ARGS="--orientations 0" bench/step3d_compare.sh ...  adds options to both benchmarks'
#   runs (an option the old engine lacks is ignored: bench/throughput.cc); with
#   BENCH_ARGS="--packing3d FILE ..." both time the packing of FILE instead of the box (case
#   packing3d, e.g. the triaxial job's compacted sample from bench/liggghts/triaxial_packing.py;
#   N is then ignored)
# OLD's engine is built in a git worktree /tmp/demd_step3d_SHA (kept between runs) with this
# tree's bench/throughput.cc, so that both are timed by the same harness; this tree is built in
# build/. Each round runs OLD then this tree: one and two threads by the wall clock, then one
# thread by the process's CPU time (--clock cpu: on a shared machine, the time the process ran
# rather than the time it waited for a core). Prints each round and, per variant (with and
# without rolling resistance) and thread count, both medians and the median ratio new / old
# over the rounds (bench/in_turns.py); on stderr, before each round, the machine's own
# two-thread figure (bench/lib/two_cores.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
[ $# -ge 1 ] || { echo "usage: bench/step3d_compare.sh OLD [ROUNDS] [N]" >&2; exit 2; }
rounds=${2:-5}
n=${3:-30000}
sha=$(git rev-parse --short "$1")
old=/tmp/demd_step3d_$sha
[ -d "$old" ] || git worktree add --detach "$old" "$sha" > /dev/null 2>&1
cp bench/throughput.cc "$old/bench/throughput.cc"
cmake -S "$old" -B "$old/build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$old/build" -j2 --target dem_bench_throughput > /dev/null
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem_bench_throughput > /dev/null
out=/tmp/demd_step3d_compare
rm -f "$out".*.csv
run() {  # $1 label, $2 binary
  local b=$2
  # shellcheck disable=SC2086  # BENCH_ARGS: words
  { $b scaling --n "$n" --steps 2000 --threads 1,2 --cases box3d ${BENCH_ARGS:-} 2>/dev/null | grep -E '^(box3d|packing3d),'
    $b scaling --n "$n" --steps 2000 --threads 1 --cases box3d --clock cpu ${BENCH_ARGS:-} 2>/dev/null |
      grep -E '^(box3d|packing3d),' | sed -E 's/^(box3d|packing3d),([^,]*),([^,]*),1,/\1,\2,\3,1cpu,/'
  } | tee >(sed "s/^/round $r $1: /" >&2) |
    awk -F, -v r="$r" -v l="$1" -v o="$out" '{t = $4; sub("cpu", "", t); f = o "." $2 ($4 ~ /cpu/ ? "+cpu_clock" : "") ".csv"; print r "," l "," t "," $6 "," $5 >> f}'
}
source bench/lib/two_cores.sh
for r in $(seq "$rounds"); do
  echo "round $r: $(two_cores)" >&2
  run old "$old/build/bench/dem_bench_throughput"
  run new build/bench/dem_bench_throughput
done
case3d="box3d of $n grains"
case "${BENCH_ARGS:-}" in *--packing3d*) case3d="the packing of BENCH_ARGS" ;; esac
echo "old = $1 ($sha), new = this tree ($(git rev-parse --short HEAD)$(git diff --quiet HEAD -- core || echo ', modified')); $case3d${BENCH_ARGS:+; $BENCH_ARGS}"
echo "$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
for f in "$out".*.csv; do
  v=${f#"$out".}
  echo "== ${v%.csv}"
  /usr/bin/python3 bench/in_turns.py "$f" new old
done
