#!/usr/bin/env python3
"""K against u/h of demd and YADE pushing the same packing, side by side (bench/yade/k_compare.sh).

    k_compare.py OUT_PREFIX NAME=SERIES ...

SERIES: a demd series.json (columns u_over_h, K, contacts) or a CSV of bench/yade/k_curve.py
(u_over_h, K, contacts). Prints a markdown table: per run, K at rest, the u/h where K first
reaches 80% of its mean over u/h 0.02 to the end (how fast K is mobilised), the largest K
averaged over windows of 0.005 in u/h and its u/h, the residual K (mean over u/h 0.10 to the
end, or over the last third of the run when it ends before 0.15), the fall of the contact
number; then the
window means of K of all runs against u/h, and how far the second run's window means lie from
the first's (up to u/h = 0.07 and over the whole run). Writes OUT_PREFIX.png (K against u/h, raw and the
0.005 windows) and OUT_PREFIX.md (the tables).
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

W = 0.005  # width of the u/h windows


def load(path):
    if path.endswith(".json"):
        s = json.load(open(path))
        c = s["columns"]
        iu, ik, ic = c.index("u_over_h"), c.index("K"), c.index("contacts")
        rows = [r for r in s["rows"] if r[ik] is not None]
        return [r[iu] for r in rows], [r[ik] for r in rows], [r[ic] for r in rows]
    u, k, n = [], [], []
    for r in csv.DictReader(open(path)):
        u.append(float(r["u_over_h"])); k.append(float(r["K"])); n.append(float(r["contacts"]))
    return u, k, n


def windows(u, k):
    bins = {}
    for a, b in zip(u, k):
        bins.setdefault(int(a / W + 1e-9), []).append(b)
    end = u[-1]
    return {i * W: sum(v) / len(v) for i, v in sorted(bins.items()) if (i + 1) * W <= end + 1e-9}


def shape(u, k, n):
    win = windows(u, k)
    if not win or not n[0]:
        sys.exit("k_compare: a run shorter than one window of %g in u/h, or without contacts" % W)
    end = u[-1]
    lo = 0.02 if end > 0.03 else end / 3
    plateau = [b for a, b in zip(u, k) if a >= lo]
    target = 0.8 * sum(plateau) / len(plateau)
    u80 = next(a for a, b in zip(u, k) if b >= target)
    r0 = 0.10 if end >= 0.15 - 1e-9 else 2 * end / 3
    res = [b for a, b in zip(u, k) if a >= r0]
    upk = max(win, key=win.get)
    return {"K at rest": "%.2f" % k[0], "u/h at 80% of the plateau": "%.4f" % u80,
            "largest K (0.005 windows)": "%.2f" % win[upk], "at u/h": "%.3f" % upk,
            "residual K": "%.2f" % (sum(res) / len(res)), "raw K_max": "%.2f" % max(k),
            "contacts start -> end": "%d -> %d" % (n[0], n[-1]),
            "contacts fall [%]": "%.1f" % (100 * (1 - n[-1] / n[0]))}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    prefix, runs = sys.argv[1], [a.split("=", 1) for a in sys.argv[2:]]
    data = {name: load(p) for name, p in runs}
    lines = []
    cols = None
    for name, (u, k, n) in data.items():
        s = shape(u, k, n)
        if cols is None:
            cols = list(s)
            lines += ["| run | " + " | ".join(cols) + " |", "|" + " --- |" * (len(cols) + 1)]
        lines.append("| %s | %s |" % (name, " | ".join(s[c] for c in cols)))
    lines.append("")
    wins = {name: windows(u, k) for name, (u, k, n) in data.items()}
    keys = sorted(set().union(*[set(w) for w in wins.values()]))
    lines += ["| u/h window | " + " | ".join("K %s" % nm for nm in wins) + " |",
              "|" + " --- |" * (len(wins) + 1)]
    for a in keys:
        lines.append("| %.3f-%.3f | %s |" % (a, a + W, " | ".join(
            "%.2f" % w[a] if a in w else "" for w in wins.values())))
    if len(wins) >= 2:
        # how closely the second run follows the first: window means compared, up to u/h = 0.07
        # (where the two runs' fluctuations still coincide) and over the whole run
        (n0, w0), (n1, w1) = list(wins.items())[:2]
        common = [a for a in keys if a in w0 and a in w1]
        lines.append("")
        for lim in (0.07, 1.0):
            dd = [abs(w0[a] - w1[a]) for a in common if a + W <= lim + 1e-9]
            if dd:
                lines.append("K windows up to u/h = %.2f (%d): mean |%s - %s| %.2f, largest %.2f; mean K %.2f and %.2f"
                             % (min(lim, common[-1] + W), len(dd), n0, n1, sum(dd) / len(dd), max(dd),
                                sum(w0[a] for a in common if a + W <= lim + 1e-9) / len(dd),
                                sum(w1[a] for a in common if a + W <= lim + 1e-9) / len(dd)))
    text = "\n".join(lines) + "\n"
    open(prefix + ".md", "w").write(text)
    print(text, end="")
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for c, (name, (u, k, n)) in zip(["tab:blue", "tab:red", "tab:green", "tab:purple"], data.items()):
        ax.plot(u, k, color=c, lw=0.5, alpha=0.45)
        w = windows(u, k)
        ax.plot([a + W / 2 for a in w], list(w.values()), color=c, lw=2, marker="o", ms=3,
                label="%s (mean over 0.005 of u/h)" % name)
    ax.set_xlabel("u/h")
    ax.set_ylabel("K = 2 E_h / (gamma h^2 d50)")
    ax.set_title("the same settled packing (d50 = 5 mm) pushed by demd and by YADE")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(prefix + ".png", dpi=110)


if __name__ == "__main__":
    main()
