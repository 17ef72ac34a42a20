#!/bin/sh
# publish.sh: copies the outputs of the full sweep (bench/accuracy/out/) into the docs: the table
# between the accuracy markers of docs/performance.md, the CSVs and the Pareto plot. run_sweep.sh
# calls it after a full sweep; it can be run alone after `sweep.py --report-only`.
#
#   bench/accuracy/publish.sh --merge v0.0015625,dt0.8_v0.025
# copies only the rows of the named settings from the out/runs.csv of a partial sweep (one with
# --settings) into docs/benchmarks_accuracy_runs.csv, replacing the same seed's and setting's row,
# in the table's order; the table, the summary and the plot stay. It refuses when a seed's
# reference in out/ differs from the one in docs/ (the errors would be against another run).
#
#   bench/accuracy/publish.sh --d50-2mm
# copies the rows and the summary of a d50 = 2 mm sweep (run_sweep.sh --d50 2, out/d50_2mm/) into
# docs/benchmarks_accuracy_runs_2mm.csv and docs/benchmarks_accuracy_summary_2mm.csv, read by
# bench/accuracy/joint_limit.py for the 2 mm limit; the 5 mm tables stay.
set -eu
cd "$(dirname "$0")/../.."
out=bench/accuracy/out
if [ "${1:-}" = "--merge" ]; then
  [ -n "${2:-}" ] || { echo "publish.sh: --merge needs a comma-separated list of settings" >&2; exit 2; }
  /usr/bin/python3 - "$out/runs.csv" docs/benchmarks_accuracy_runs.csv "$2" <<'PY'
import csv, sys
sys.path.insert(0, "bench/accuracy")
import sweep  # noqa: E402  (the settings table, for the row order)
src, dst, names = sys.argv[1], sys.argv[2], [n for n in sys.argv[3].split(",") if n]
order = {n: i for i, (n, _, _) in enumerate(sweep.SETTINGS)}
for n in names:
    if n not in order:
        sys.exit("publish.sh: unknown setting %r" % n)
with open(dst) as f:
    rd = csv.DictReader(f)
    cols, rows = rd.fieldnames, list(rd)
with open(src) as f:
    new = list(csv.DictReader(f))
key = lambda r: (int(r["seed"]), r["setting"])
have = {key(r): r for r in rows}
for r in new:
    if r["setting"] == sweep.REFERENCE and key(r) in have:
        old = have[key(r)]
        for c in ("K_max", "K_residual", "contacts_end", "push_steps"):
            if r[c] != old[c]:
                sys.exit("publish.sh: seed %s: the reference's %s is %s in %s, %s in %s; run the whole sweep"
                         % (r["seed"], c, r[c], src, old[c], dst))
added = 0
for r in new:
    if r["setting"] in names and r["status"] == "ok":
        have[key(r)] = {c: r.get(c, "") for c in cols}
        added += 1
out = sorted(have.values(), key=lambda r: (int(r["seed"]), order.get(r["setting"], len(order))))
with open(dst, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=cols, lineterminator="\n")  # the docs keep Unix line ends
    w.writeheader()
    w.writerows(out)
sys.stderr.write("publish.sh: %d row(s) of %s merged into %s\n" % (added, ",".join(names), dst))
PY
  exit 0
fi
if [ "${1:-}" = "--d50-2mm" ]; then
  for f in runs.csv summary.csv; do
    [ -s "$out/d50_2mm/$f" ] || { echo "publish.sh: $out/d50_2mm/$f is missing; run bench/accuracy/run_sweep.sh --d50 2" >&2; exit 1; }
  done
  cp "$out/d50_2mm/runs.csv" docs/benchmarks_accuracy_runs_2mm.csv
  cp "$out/d50_2mm/summary.csv" docs/benchmarks_accuracy_summary_2mm.csv
  echo "publish.sh: docs/benchmarks_accuracy_runs_2mm.csv, docs/benchmarks_accuracy_summary_2mm.csv" >&2
  exit 0
fi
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
