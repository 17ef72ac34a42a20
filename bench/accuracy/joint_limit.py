#!/usr/bin/python3
"""joint_limit.py: the quasi-static limit v -> 0 of each packing from two wall-speed ladders at
once, the local damping's and the contact dashpot's, which must meet at the same K as the wall
slows (docs/performance.md, "The limit from both dampings").

    /usr/bin/python3 bench/accuracy/joint_limit.py [--set LABEL=RUNS.csv ...] [--vmax 0.05]
        [--csv docs/benchmarks_accuracy_joint_limit.csv] [--doc docs/performance.md] [--no-write]

Each --set names a body and its sweep rows (bench/accuracy/sweep.py's runs.csv); the default
is the two published ones, `5mm=docs/benchmarks_accuracy_runs.csv` and
`2mm=docs/benchmarks_accuracy_runs_2mm.csv`.

The two ladders of a packing
----------------------------
  local    the rows of limit.py's ladder: dt_safety 0.8, Cundall's local damping alpha = 0.08
           (paper eq. 7), no other override but the wall speed v;
  dashpot  the rows a0_z0.3_v<v>: dt_safety 0.8, no local damping, a normal dashpot of damping
           ratio zeta = 0.3 at each contact (numerics.contact_damping; docs/physics.md).
Both take the paper's contact law, and both dissipations vanish from the quasi-static answer as
v -> 0 (a grain's mean acceleration goes to zero, and so do the relative velocities at its
contacts), so the two share one limit K0 per packing; they approach it differently (the local
damping from above, by its drag on the body that moves with the wall).

The form
--------
  K_local(v)   = K0_s + a_s v^p
  K_dashpot(v) = K0_s + b_s v^q
fitted on the rungs v <= --vmax (default 0.05 m/s) of both ladders of every packing s at once:
p and q are shared by the packings of a metric, K0_s, a_s, b_s are per packing; least squares on
K / mean_s (each packing weighs the same); p on a grid 0.05-3 and q on one 0.5-3 (step 0.02),
the rest linear at each (p, q). q stops at 0.5 because a smaller exponent turns the dashpot's
term into a constant offset over the ladder (v^q changes by less than 1.5 times over its 16-fold
range of v at q < 0.15), which frees its level from K0 and leaves the limit to the local ladder
alone; the dashpot's force is linear in the relative velocity at the contacts, which a
quasi-static flow sets in proportion to v, so q near 1 is what the physics expects. The relative noise sigma is the pooled residual sqrt(SSE / (N - 3 S - 2)). K0's
uncertainty: the least-squares standard error at the best (p, q) with that sigma, combined in
quadrature with the largest change of K0 over the (p, q) whose SSE lies within sigma^2 of the
minimum, and in quadrature with the prior's part: the change of K0 when q runs from 0.05 instead
(the same fit, "K0 with q from 0.05"). A K0 whose uncertainty exceeds MAX_REL_UNC (10%) of it
is not determined: the ladders do not pin it, and no error is quoted against it. No K0 is quoted
either for the final contacts where it exceeds a packing's contacts at the start of the push
(the push only breaks contacts).

Reported per body, metric and packing: the joint K0 with its uncertainty, the exponents, the
rms residual, K0 of the local ladder alone fitted the same way with its own shared p (limit.py's
form, on the same rungs), and the signed errors against the joint K0 of the presets reference
(local, 0.0125 m/s) and accurate (dashpot, 0.0125 m/s); then the scatter of K0 between the
packings. Outputs: the CSV (--csv), the Markdown on stdout and between the markers
<!-- BEGIN joint-limit --> / <!-- END joint-limit --> of --doc. Uses numpy (/usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from damping import PAPER_ALPHA, damping_of  # noqa: E402
from limit import fit_power, fnum, is_ladder, lsq, put_in_doc, read_runs, write_csv  # noqa: E402

METRICS = [("K_max", "K_max"), ("K_residual", "residual K"), ("contacts_end", "final contacts")]
P_GRID = np.round(np.arange(0.05, 3.0 + 1e-9, 0.02), 2)  # the local ladder's exponent, as limit.py's
Q_GRID = np.round(np.arange(0.5, 3.0 + 1e-9, 0.02), 2)  # the dashpot's (why from 0.5: the header)
Q_GRID_FREE = np.round(np.arange(0.05, 3.0 + 1e-9, 0.02), 2)  # the same without that prior
MAX_REL_UNC = 0.10  # a K0 known less well than this is not determined
DASHPOT_ZETA = 0.3
# the presets, their sweep rows, and whether the first table shows them (the CSV has them all:
# GET /api/v1/scenes and every job's K_error read them, api/k_error.h)
COMPARED = [("fast", "fast", False), ("default", "dt0.8", False), ("reference", "reference", True),
            ("accurate", "a0_z0.3_v0.0125", True), ("balanced", "a0_z0.6_v0.05", False)]
# the settings held against the joint K0 in the run-time table: the presets, then the dashpot at
# faster walls and at zeta = 0.6 (sweep.py's rows; a row missing from a body is left out)
TIMED = [("fast", "fast"), ("default", "dt0.8"), ("reference", "reference"),
         ("accurate", "a0_z0.3_v0.0125"), ("", "a0_z0.3_v0.025"), ("", "a0_z0.3_v0.05"),
         ("", "a0_z0.3_v0.1"), ("", "a0_z0.3_v0.2"), ("balanced", "a0_z0.6_v0.05"), ("", "a0_z0.6_v0.1")]
DEFAULT_SETS = [("5mm", os.path.join(REPO, "docs", "benchmarks_accuracy_runs.csv")),
                ("2mm", os.path.join(REPO, "docs", "benchmarks_accuracy_runs_2mm.csv"))]


def is_dashpot_ladder(r):
    """A run at dt_safety 0.8 with no local damping and the dashpot zeta = 0.3, nothing else."""
    return damping_of(r) == (0.0, DASHPOT_ZETA)


def two_ladders(rows, key, vmax):
    """seed -> (v_local, K_local, v_dashpot, K_dashpot) of the rungs v <= vmax, for the seeds
    with at least two rungs on each ladder."""
    out = {}
    for (seed, _), r in rows.items():
        if r.get(key, "") == "" or float(r["wall_velocity"]) > vmax * (1 + 1e-9):
            continue
        kind = 0 if is_ladder(r) else 1 if is_dashpot_ladder(r) else None
        if kind is not None:
            out.setdefault(seed, ([], []))[kind].append((float(r["wall_velocity"]), float(r[key])))
    data = {}
    for s, (lo, da) in out.items():
        if len(lo) >= 2 and len(da) >= 2:
            lo, da = sorted(lo), sorted(da)
            data[s] = tuple(np.array(x) for x in ([t[0] for t in lo], [t[1] for t in lo],
                                                  [t[0] for t in da], [t[1] for t in da]))
    return data


def design(vl, vd, p, q):
    """columns K0, a (local), b (dashpot)"""
    n_l, n_d = len(vl), len(vd)
    A = np.zeros((n_l + n_d, 3))
    A[:, 0] = 1.0
    A[:n_l, 1] = vl ** p
    A[n_l:, 2] = vd ** q
    return A


def fit_joint(data, q_grid=Q_GRID):
    seeds = sorted(data)
    scale = {s: float(np.mean(np.concatenate([data[s][1], data[s][3]]))) for s in seeds}
    ys = {s: np.concatenate([data[s][1], data[s][3]]) / scale[s] for s in seeds}
    n_tot = sum(len(ys[s]) for s in seeds)
    dof = n_tot - 3 * len(seeds) - 2
    sse = np.zeros((len(P_GRID), len(q_grid)))
    coef = {}
    for ip, p in enumerate(P_GRID):
        for iq, q in enumerate(q_grid):
            tot, cs = 0.0, {}
            for s in seeds:
                c, e = lsq(design(data[s][0], data[s][2], p, q), ys[s])
                cs[s] = c
                tot += e
            sse[ip, iq] = tot
            coef[(ip, iq)] = cs
    ip, iq = np.unravel_index(int(np.argmin(sse)), sse.shape)
    best = sse[ip, iq]
    sigma = math.sqrt(best / dof) if dof > 0 else float("nan")
    inside = list(zip(*np.where(sse <= best + (sigma ** 2 if math.isfinite(sigma) else 0.0))))
    p, q = float(P_GRID[ip]), float(q_grid[iq])
    out = {"p": p, "q": q, "sigma_rel": sigma, "dof": dof, "n": n_tot,
           "p_range": (float(min(P_GRID[i] for i, _ in inside)), float(max(P_GRID[i] for i, _ in inside))),
           "q_range": (float(min(q_grid[j] for _, j in inside)), float(max(q_grid[j] for _, j in inside))),
           "seeds": {}}
    for s in seeds:
        A = design(data[s][0], data[s][2], p, q)
        c = coef[(ip, iq)][s]
        res = ys[s] - A @ c
        cov = (sigma ** 2) * np.linalg.pinv(A.T @ A) if math.isfinite(sigma) else np.full((3, 3), np.nan)
        u_stat = math.sqrt(max(cov[0, 0], 0.0)) * scale[s]
        u_pq = max(abs(coef[k][s][0] - c[0]) for k in inside) * scale[s]
        out["seeds"][s] = {"K0": c[0] * scale[s], "a": c[1] * scale[s], "b": c[2] * scale[s],
                           "u": math.hypot(u_stat, u_pq), "u_stat": u_stat, "u_pq": u_pq,
                           "rms_rel": float(np.sqrt(np.mean(res ** 2))) / abs(c[0]),
                           "n_local": len(data[s][0]), "n_dashpot": len(data[s][2]),
                           "v_min": float(min(data[s][0].min(), data[s][2].min()))}
    return out


def body_tables(label, path, rows, vmax):
    md, csv_rows, floors, limits, limits_free = [], [], [], {}, {}
    md.append("**%s** (%s), rungs v <= %g m/s:" % (label, os.path.relpath(path, REPO), vmax))
    md.append("")
    md.append("| metric | seed | rungs: local / dashpot | K0, both ladders | p (local) / q (dashpot), shared (ranges) | rms residual [%] | K0 with q from 0.05 (q) | K0, local ladder alone | reference against K0 [%] | accurate against K0 [%] |")
    md.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for key, mlabel in METRICS:
        data = two_ladders(rows, key, vmax)
        if not data:
            continue
        seeds = sorted(data)
        fit = fit_joint(data)
        free = fit_joint(data, Q_GRID_FREE)  # q from 0.05: what the prior q >= 0.5 adds
        local = fit_power({s: (data[s][0], data[s][1]) for s in seeds})
        k0s = []
        for s in seeds:
            f = dict(fit["seeds"][s])
            f["u_fit"] = f["u"]  # the fit's own, then with the prior's part (the header)
            f["u"] = math.hypot(f["u"], free["seeds"][s]["K0"] - f["K0"])
            pinned = f["u"] <= MAX_REL_UNC * abs(f["K0"])
            ok, ok_local = pinned, local["determined"]
            if key == "contacts_end":
                start = [float(r["contacts_start"]) for (sd, _), r in rows.items()
                         if sd == s and r.get("contacts_start", "") != "" and
                         (is_ladder(r) or is_dashpot_ladder(r))]
                ok = ok and (not start or f["K0"] <= min(start))
                ok_local = ok_local and (not start or local["seeds"][s]["K0"] <= min(start))
            errs = {}
            for pname, row, _ in COMPARED:
                r = rows.get((s, row))
                if r is not None and r.get("status") == "ok" and r.get(key, "") != "" and ok:
                    x = float(r[key])
                    errs[pname] = (100.0 * (x - f["K0"]) / f["K0"], 100.0 * x * f["u"] / f["K0"] ** 2)
            lo, fr = local["seeds"][s], free["seeds"][s]
            csv_rows.append({"body": label, "metric": key, "seed": s, "form": "joint",
                             "limit_determined": "yes" if ok else "no",
                             "K0": f["K0"] if ok else float("nan"), "K0_unc": f["u"] if ok else float("nan"),
                             "exponent_p": fit["p"], "p_lo": fit["p_range"][0], "p_hi": fit["p_range"][1],
                             "exponent_q": fit["q"], "q_lo": fit["q_range"][0], "q_hi": fit["q_range"][1],
                             "sigma_rel_pct": 100.0 * fit["sigma_rel"], "rms_rel_pct": 100.0 * f["rms_rel"],
                             "n_local": f["n_local"], "n_dashpot": f["n_dashpot"], "v_fit_max": vmax,
                             "coef_a": f["a"], "coef_b": f["b"],
                             "K0_local": lo["K0"] if ok_local else float("nan"),
                             "K0_local_unc": lo["u"] if ok_local else float("nan"),
                             "K0_fit_unc": f["u_fit"], "K0_qfree": fr["K0"], "K0_qfree_unc": fr["u"],
                             "exponent_q_free": free["q"], "K0_candidate": f["K0"],
                             **{"err_%s_pct" % k: v[0] for k, v in errs.items()},
                             **{"err_%s_unc_pct" % k: v[1] for k, v in errs.items()}})
            if ok:
                k0s.append(f["K0"])
                limits[(key, s)] = f["K0"]
            limits_free[(key, s)] = fr["K0"]
            md.append("| %s | %d | %d / %d | %s | %.2f / %.2f (%.2f-%.2f / %.2f-%.2f) | %.1f | %s | %s | %s | %s |" % (
                mlabel, s, f["n_local"], f["n_dashpot"],
                ("%s ± %s" % (fnum(f["K0"]), fnum(f["u"], 2))) if ok else
                ("not determined (%s ± %s: above the contacts at the start)" % (fnum(f["K0"]), fnum(f["u"], 2))
                 if pinned else "not determined (%s ± %s, over %.0f%%)" % (
                     fnum(f["K0"]), fnum(f["u"], 2), 100 * MAX_REL_UNC)),
                fit["p"], fit["q"], fit["p_range"][0], fit["p_range"][1], fit["q_range"][0], fit["q_range"][1],
                100.0 * f["rms_rel"],
                "%s ± %s (%.2f)" % (fnum(fr["K0"]), fnum(fr["u"], 2), free["q"]),
                ("%s ± %s" % (fnum(lo["K0"]), fnum(lo["u"], 2))) if ok_local else "not determined",
                *["%+.1f ± %.1f" % errs[k] if k in errs else "-" for k, _, shown in COMPARED if shown]))
        for name, rng, grid in (("p", fit["p_range"], P_GRID), ("q", fit["q_range"], Q_GRID)):
            if rng[0] <= grid[0] or rng[1] >= grid[-1]:
                floors.append("%s: %s reaches the end of its grid (%g-%g), so K0's uncertainty is "
                              "a lower bound" % (mlabel, name, grid[0], grid[-1]))
        if len(k0s) > 1:
            k0 = np.array(k0s)
            m, sd = float(np.mean(k0)), float(np.std(k0, ddof=1))
            md.append("| %s | between packings | | mean %s, std %s (%.*f%%) | | pooled sigma %.1f%% | | | | |" % (
                mlabel, fnum(m), fnum(sd, 3), 1 if sd < 0.095 * m else 0, 100.0 * sd / m,
                100.0 * fit["sigma_rel"]))
            csv_rows.append({"body": label, "metric": key, "seed": "scatter", "form": "joint", "K0": m,
                             "scatter_std_pct": 100.0 * sd / m,
                             "scatter_range_pct": 100.0 * (float(np.max(k0)) - float(np.min(k0))) / m,
                             "sigma_rel_pct": 100.0 * fit["sigma_rel"]})
    md.append("")
    if floors:
        md += ["Exponent ranges: " + "; ".join(floors) + ".", ""]
    md += timed_table(label, rows, limits, limits_free)
    return md, csv_rows


def timed_table(label, rows, limits, limits_free):
    """Run time against the error from the joint K0: per setting of TIMED found on every packing
    of the fit, the median push time and the signed errors of K_max and residual K per packing,
    against K0 where it is determined and against K0 with q free (the prior's weight) beside it."""
    seeds = sorted({s for (_, s) in limits_free})
    md = ["Run time against the error from K0 (%s; errors seed %s, signed; \"-\": K0 not determined):" % (
              label, " / ".join(map(str, seeds))),
          "", "| setting | preset | wall [m/s] | local damping | zeta | push steps, median | push [s], median | "
              "K_max error [%] | residual K error [%] | largest error [%] | K_max / residual K error against K0 with q from 0.05 [%] |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for preset, name in TIMED:
        rs = [rows.get((s, name)) for s in seeds]
        if any(r is None or r.get("status") != "ok" for r in rs):
            continue
        cells, worst = [], None
        for lim in (limits, limits_free):
            for key in ("K_max", "K_residual"):
                errs = []
                for s, r in zip(seeds, rs):
                    if (key, s) not in lim or r.get(key, "") == "":
                        errs.append(None)
                        continue
                    e = 100.0 * (float(r[key]) - lim[(key, s)]) / lim[(key, s)]
                    errs.append(e)
                    if lim is limits:
                        worst = max(worst or 0.0, abs(e))
                cells.append(" / ".join("-" if e is None else "%+.0f" % e for e in errs))
        alpha, zeta = damping_of(rs[0]) or (PAPER_ALPHA, 0.0)
        push = float(np.median([float(r["push_wall_s"]) for r in rs]))
        steps = float(np.median([float(r["push_steps"]) for r in rs]))
        md.append("| %s | %s | %g | %s | %s | %s | %s | %s | %s | %s | %s / %s |" % (
            name, preset or "-", float(rs[0]["wall_velocity"]), "%g" % alpha, "%g" % zeta, "{:,}".format(int(round(steps))), fnum(push, 3),
            cells[0], cells[1], "-" if worst is None else "%.0f" % worst, cells[2], cells[3]))
    md.append("")
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", action="append", default=None, metavar="LABEL=RUNS.csv",
                    help="a body and its sweep rows (repeatable; default 5mm and 2mm, the published ones)")
    ap.add_argument("--vmax", type=float, default=0.05, help="fastest rung fitted [m/s] (default 0.05)")
    ap.add_argument("--csv", default=os.path.join(REPO, "docs", "benchmarks_accuracy_joint_limit.csv"))
    ap.add_argument("--doc", default=None, help="put the tables between <!-- BEGIN joint-limit --> and "
                    "<!-- END joint-limit --> of this file (docs/performance.md)")
    ap.add_argument("--no-write", action="store_true", help="print the tables only")
    args = ap.parse_args()
    sets = [tuple(s.split("=", 1)) for s in args.set] if args.set else DEFAULT_SETS
    md, csv_rows = [], []
    for label, path in sets:
        if not os.path.exists(path):
            sys.exit("joint_limit.py: no %s" % path)
        m, c = body_tables(label, path, read_runs([path]), args.vmax)
        md += m
        csv_rows += c
    text = "\n".join(md)
    sys.stdout.write(text + "\n")
    if args.no_write:
        return 0
    # limit.py's columns where they mean the same (metric, seed, form, limit_determined first)
    cols = ["metric", "seed", "form", "limit_determined", "body", "exponent_p", "p_lo", "p_hi", "exponent_q",
            "q_lo", "q_hi", "K0", "K0_unc", "n_local", "n_dashpot", "v_fit_max", "rms_rel_pct", "sigma_rel_pct",
            "coef_a", "coef_b", "K0_local", "K0_local_unc", "K0_fit_unc", "K0_candidate", "K0_qfree",
            "K0_qfree_unc", "exponent_q_free"] + \
           ["err_%s%s_pct" % (p, u) for p, _, _ in COMPARED for u in ("", "_unc")] + \
           ["scatter_std_pct", "scatter_range_pct"]
    write_csv(args.csv, cols, csv_rows, lineterminator="\n")
    sys.stderr.write("joint_limit.py: %s\n" % args.csv)
    if args.doc:
        put_in_doc(args.doc, "joint-limit", "joint_limit.py", text)
        sys.stderr.write("joint_limit.py: the tables in %s\n" % args.doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
