#!/usr/bin/env python3
"""Where the resultant rotation omega^c of a run's last frame is largest, row by row, and how the
lowest window row (the layer the rough bottom shears) rotates along the body.

    omega_rows.py NAME=RUN_DIR ...

For each run (frames/index.json and the last frame's rotation.json, written by `dem run`): a
markdown table with one column per run (one table per geometry of the window rows, i.e. per
d50), one row per second window row (its centre height y [m]):
the largest omega^c of the row [deg] @ its x [m]; then a table of the lowest window row's mean
omega^c [deg] over 0.06 m bins of x from 0.04 m on (the wall face is at 0.035 m at u/h = 0.15).
"""
import json
import os
import sys


def last_grid(d):
    index = json.load(open(os.path.join(d, "frames", "index.json")))
    last = index[-1]
    g = json.load(open(os.path.join(d, "frames", "%06d" % last["frame"], "rotation.json")))
    nx, ny = g["nx"], g["ny"]
    vals = [v if isinstance(v, (int, float)) else 0.0 for v in g["values"]]
    rows = [vals[j * nx:(j + 1) * nx] for j in range(ny)]
    counts = [g["counts"][j * nx:(j + 1) * nx] for j in range(ny)]
    xs = [g["origin"][0] + i * g["spacing"][0] for i in range(nx)]
    ys = [g["origin"][1] + j * g["spacing"][1] for j in range(ny)]
    return rows, counts, xs, ys, last["body"]


def main():
    runs = [a.split("=", 1) for a in sys.argv[1:]]
    if not runs:
        sys.exit(__doc__)
    grids = [(name, last_grid(d)) for name, d in runs]
    # one table per row geometry (runs of another d50 have other window rows)
    groups = {}
    for name, g in grids:
        ys = g[3]
        groups.setdefault((round(ys[0], 6), round(ys[1] - ys[0], 6)), []).append((name, g))
    for group in groups.values():
        print("| y [m] | " + " | ".join("%s: largest omega^c [deg] @ x [m]" % n for n, _ in group) + " |")
        print("|" + " --- |" * (len(group) + 1))
        ys_all = max((g[3] for _, g in group), key=len)
        for j in range(1, len(ys_all), 2):
            cells = []
            for _, (rows, counts, xs, ys, _) in group:
                if j >= len(ys):
                    cells.append("")
                    continue
                best = max((rows[j][i], xs[i]) for i in range(len(xs)) if counts[j][i] > 0)
                cells.append("%.1f @ %.3f" % best)
            print("| %.3f | " % ys_all[j] + " | ".join(cells) + " |")
        print()
    edges = [0.04 + 0.06 * k for k in range(13)]
    print("| run | far end [m] | " + " | ".join("%.2f-%.2f" % (a, b) for a, b in zip(edges, edges[1:])) + " |")
    print("|" + " --- |" * (len(edges) + 1))
    for name, (rows, counts, xs, ys, body) in grids:
        cells = []
        for a, b in zip(edges, edges[1:]):
            v = [rows[0][i] for i in range(len(xs)) if a <= xs[i] < b and counts[0][i] > 0]
            cells.append("%.1f" % (sum(v) / len(v)) if v else "")
        print("| %s | %.2f | " % (name, body[2]) + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
