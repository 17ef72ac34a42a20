#!/usr/bin/env python3
"""Shape of the K curve of finished earth-pressure runs, as one markdown table row per run.

    k_curve.py [--params a,b,...] NAME=RUN_DIR ...

For each run folder (summary.json, series.json, job.json; a run the stability guard stopped has
series.json and a NAME.err beside its folder, whose last line is printed instead) the columns
are: the job parameters named by --params (params.<name>, numerics.<name> or params.material.<name>), e0, K at
rest (the first sample, u = 0), the u/h where the raw K first reaches 80% of its mean over u/h
0.02-0.15 (how fast K is mobilised; the paper's K hardens up to its peak at u/h = 0.03), the
largest K averaged over windows of 0.005 in u/h and its u/h, the residual K (mean over u/h
0.10-0.15), the raw K_max, the drop from the largest window to the residual, and the fall of the
contact number from the start of the push to its end.
"""
import json
import os
import sys


def param(job, name):
    p = job.get("params", {})
    if name in p:
        return p[name]
    if name in job.get("numerics", {}):
        return job["numerics"][name]
    return p.get("material", {}).get(name, "")


def row(name, d, params):
    job = json.load(open(os.path.join(d, "job.json")))
    ser = json.load(open(os.path.join(d, "series.json")))
    c = ser["columns"]
    iu, ik = c.index("u_over_h"), c.index("K")
    rows = [r for r in ser["rows"] if r[ik] is not None]
    cells = [name] + ["%g" % v if isinstance(v, (int, float)) else str(v) for v in (param(job, q) for q in params)]
    err = d.rstrip("/") + ".err"
    if os.path.exists(err):
        msg = open(err).read().strip().splitlines()[-1].replace("|", "/")
        cells += ["", "%.2f" % rows[0][ik],
                  "stopped by the stability guard at u/h = %.4f, K = %.1f (largest so far %.1f): %s"
                  % (rows[-1][iu], rows[-1][ik], max(r[ik] for r in rows), msg)] + [""] * 6
        return "| " + " | ".join(cells) + " |"
    s = json.load(open(os.path.join(d, "summary.json")))
    bins = {}
    for r in rows:
        bins.setdefault(int(r[iu] / 0.005), []).append(r[ik])
    mean = {k * 0.005: sum(v) / len(v) for k, v in bins.items() if k * 0.005 < 0.15}
    u_pk = max(mean, key=mean.get)
    plateau = [r[ik] for r in rows if 0.02 <= r[iu] <= 0.15]
    target = 0.8 * sum(plateau) / len(plateau)
    u80 = next(r[iu] for r in rows if r[ik] >= target)
    res = s["K_residual"] if s["K_residual"] is not None else float("nan")  # null: no residual window
    cells += ["%.3f" % s["e0"], "%.2f" % rows[0][ik], "%.4f" % u80, "%.2f" % mean[u_pk], "%.3f" % u_pk,
              "%.2f" % res, "%.2f" % s["K_max"], "%.0f" % (100 * (1 - res / mean[u_pk])),
              "%.1f" % (100 * (1 - s["contacts_end"] / s["contacts_start"]))]
    return "| " + " | ".join(cells) + " |"


def main():
    args = sys.argv[1:]
    params = []
    if len(args) >= 2 and args[0] == "--params":
        params = [p for p in args[1].split(",") if p]
        args = args[2:]
    if not args:
        sys.exit(__doc__)
    head = (["run"] + params + ["e0", "K at rest", "u/h at 80% of the plateau", "largest K (0.005 windows)",
                                "at u/h", "residual K", "raw K_max", "drop largest -> residual [%]",
                                "contacts fall [%]"])
    print("| " + " | ".join(head) + " |")
    print("|" + " --- |" * len(head))
    for a in args:
        name, d = a.split("=", 1)
        print(row(name, d, params))


if __name__ == "__main__":
    main()
