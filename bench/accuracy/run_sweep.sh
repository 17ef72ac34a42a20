#!/bin/sh
# run_sweep.sh: the run-time-against-error benchmark in one command: settles each
# seed's packing once, pushes the wall with every setting of the table in sweep.py from that same
# packing, and writes runs.csv, settle.csv, summary.csv, pareto.png and table.md (the table for
# docs/performance.md) into bench/accuracy/out/ (bench/accuracy/out/quick/ with --quick; bench/accuracy/out/d50_2mm/ with --d50 2, not copied into docs/).
#
#   bench/accuracy/run_sweep.sh                  # the full sweep: 3 seeds x 26 settings, d50 = 5 mm (about an hour)
#   bench/accuracy/run_sweep.sh --quick          # test: 1 seed, 3 settings, small body, ~15 s
#   DEM=build-sweep/server/dem bench/accuracy/run_sweep.sh --seeds 1,2 --settings dt0.5,fast
#
# Every argument goes to sweep.py (its header documents the design, metrics and outputs;
# `--help`, `--list`). DEM names the dem CLI binary (default build/server/dem; built in build/
# with the Release type when it is missing). The sweep is resumable: finished runs are kept.
# Cost of the full sweep on the 2-core machine: about an hour with --jobs 2 (the default; the v0.0015625 pushes take 6-7 minutes each, the
# v0.00078125 ones about 19).
set -eu
cd "$(dirname "$0")/../.."
DEM=${DEM:-build/server/dem}
if [ ! -x "$DEM" ]; then
  echo "run_sweep.sh: no $DEM; building it" >&2
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j2 --target dem
  DEM=build/server/dem
fi
/usr/bin/python3 bench/accuracy/sweep.py --dem "$DEM" "$@"
# a full sweep (every seed and setting of the table) goes into the docs
case " $* " in
  *" --quick"*|*" --settings"*|*" --seeds"*|*" --d50"*) ;;  # a partial or other sweep (also --x=y): docs/ stay
  *) bench/accuracy/publish.sh ;;
esac
