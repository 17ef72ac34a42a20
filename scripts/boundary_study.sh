#!/usr/bin/env bash
# What each wall/bottom boundary does to K: the default d50 = 5 mm job (seed 1) with each of the
# three boundaries of params.boundary (rough_grains, the default; no_slip and frictional
# planes), both threads, one job at a time; prints a markdown table (docs/validation_notes.md).
#   scripts/boundary_study.sh      (3 jobs: about 1-2 minutes; finished runs in out/boundary/ are reused)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
out=${DEMD_BOUNDARY_OUT:-out/boundary}
mkdir -p "$out"
for b in rough_grains no_slip frictional; do
  job="{\"scene\": \"earth_pressure\", \"params\": {\"boundary\": \"$b\"}}"
  if { [ -s "$out/$b/summary.json" ] || [ -s "$out/$b.err" ]; } && [ "$(cat "$out/$b.json" 2>/dev/null)" = "$job" ]; then
    continue
  fi
  echo "$job" > "$out/$b.json"
  rm -rf "${out:?}/$b" "$out/$b.err"
  # a run the stability guard stops is reported, not fatal: its message goes into the table
  build/server/dem run "$out/$b.json" --out "$out/$b" --quiet > /dev/null 2> "$out/$b.log" ||
    mv "$out/$b.log" "$out/$b.err"
  rm -f "$out/$b.log"
done
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
print("| boundary | K at rest | u/h at 80% of the plateau | largest K (0.005 windows) | at u/h | residual K | raw K_max | contacts fall [%] |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for b in ["rough_grains", "no_slip", "frictional"]:
    d = os.path.join(out, b)
    ser = json.load(open(os.path.join(d, "series.json")))
    c = ser["columns"]; iu, ik = c.index("u_over_h"), c.index("K")
    rows = [r for r in ser["rows"] if r[ik] is not None]
    err = os.path.join(out, b + ".err")
    if os.path.exists(err):
        msg = open(err).read().strip().splitlines()[-1]
        print("| %s | %.2f | stopped by the stability guard at u/h = %.4f, K = %.1f (largest K so far %.1f): %s | | | | | |" % (
            b, rows[0][ik], rows[-1][iu], rows[-1][ik], max(r[ik] for r in rows), msg.replace("|", "/")))
        continue
    s = json.load(open(os.path.join(d, "summary.json")))
    bins = {}
    for r in rows:
        bins.setdefault(int(r[iu] / 0.005), []).append(r[ik])
    mean = {k * 0.005: sum(v) / len(v) for k, v in bins.items() if k * 0.005 < 0.15}
    u_pk = max(mean, key=mean.get)
    plateau = [r[ik] for r in rows if 0.02 <= r[iu] <= 0.15]
    target = 0.8 * sum(plateau) / len(plateau)
    u80 = next(r[iu] for r in rows if r[ik] >= target)
    print("| %s | %.2f | %.4f | %.2f | %.3f | %.2f | %.2f | %.1f |" % (
        b, rows[0][ik], u80, mean[u_pk], u_pk, s["K_residual"], s["K_max"],
        100 * (1 - s["contacts_end"] / s["contacts_start"])))
PY
