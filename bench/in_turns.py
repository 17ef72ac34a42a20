#!/usr/bin/env python3
"""Summary of a comparison run in turns (bench/*compare*.sh): medians and the median ratio.

    in_turns.py FILE A B

FILE holds lines "round,label,threads,particle_steps_per_s[,contacts_per_grain]" for the two
labels A and B (one line per label, thread count and round). For each thread count it prints
both medians over the rounds and the median and range of the per-round ratio A / B: the cores of
this machine drift in speed over minutes, so a ratio is taken within each round, where both ran
minutes apart at most.
"""
import statistics
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    path, a, b = sys.argv[1:4]
    v, cpg = {}, {}
    for line in open(path):
        f = line.strip().split(",")
        if len(f) < 4:
            continue
        key = (int(f[0]), f[1], int(f[2]))
        v[key] = float(f[3])
        if len(f) > 4 and f[4]:
            cpg[key] = float(f[4])
    for t in sorted({k[2] for k in v}):
        rounds = sorted(r for (r, lab, tt) in v if tt == t and lab == a and (r, b, t) in v)
        if not rounds:
            continue
        va = [v[(r, a, t)] for r in rounds]
        vb = [v[(r, b, t)] for r in rounds]
        ratio = [x / y for x, y in zip(va, vb)]
        extra = ""
        if all((r, lab, t) in cpg for r in rounds for lab in (a, b)):
            extra = " (contacts per grain: %s %.2f, %s %.2f)" % (
                a, statistics.median(cpg[(r, a, t)] for r in rounds),
                b, statistics.median(cpg[(r, b, t)] for r in rounds))
        print("threads %d: %s %.3g, %s %.3g particle-steps/s (medians of %d rounds); ratio %s / %s median %.2f, "
              "range %.2f-%.2f%s" % (t, a, statistics.median(va), b, statistics.median(vb), len(rounds), a, b,
                                      statistics.median(ratio), min(ratio), max(ratio), extra))


if __name__ == "__main__":
    main()
