#!/bin/sh
# publish.sh: copies the outputs of the full sweep (bench/accuracy/out/) into the docs: the table
# between the accuracy markers of docs/performance.md, the CSVs and the Pareto plot. run_sweep.sh
# calls it after a full sweep; it can be run alone after `sweep.py --report-only`.
set -eu
cd "$(dirname "$0")/../.."
out=bench/accuracy/out
for f in table.md runs.csv summary.csv pareto.png; do
  [ -s "$out/$f" ] || { echo "publish.sh: $out/$f is missing; run bench/accuracy/run_sweep.sh" >&2; exit 1; }
done
mkdir -p docs/img
cp "$out/runs.csv" docs/benchmarks_accuracy_runs.csv
cp "$out/summary.csv" docs/benchmarks_accuracy_summary.csv
cp "$out/pareto.png" docs/img/benchmarks_pareto.png
/usr/bin/python3 - "$out/table.md" docs/performance.md <<'PY'
import sys
table = open(sys.argv[1]).read().strip()
doc = open(sys.argv[2]).read()
b, e = "<!-- BEGIN accuracy -->", "<!-- END accuracy -->"
if b not in doc or e not in doc:
    sys.exit("publish.sh: docs/performance.md has no accuracy markers")
i, j = doc.index(b), doc.index(e) + len(e)
open(sys.argv[2], "w").write(doc[:i] + table + doc[j:])
PY
echo "publish.sh: docs/performance.md, docs/benchmarks_accuracy_*.csv, docs/img/benchmarks_pareto.png" >&2
