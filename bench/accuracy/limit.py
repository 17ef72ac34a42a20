#!/usr/bin/python3
"""limit.py: the quasi-static limit v -> 0 of K_max, residual K and the final contacts, per packing
(docs/performance.md, "The quasi-static limit").

    /usr/bin/python3 bench/accuracy/limit.py [--runs docs/benchmarks_accuracy_runs.csv ...]
        [--vmax 0.05] [--csv docs/benchmarks_accuracy_limit.csv] [--md FILE]
        [--plot docs/img/benchmarks_limit.png] [--doc docs/performance.md] [--no-write]

The ladder
----------
From the sweep's per-run rows (bench/accuracy/sweep.py, runs.csv; several --runs files are merged,
a later file's row replacing an earlier one of the same seed and setting), the wall-speed ladder
of each seed is every successful run at dt_safety 0.8 with no other override (no mass scaling, the
engine's own skin, the scene's own material): dt0.8_v0.2, fast, dt0.8, dt0.8_v0.025, reference,
v0.00625, v0.003125, v0.0015625, v0.00078125 where present. Other time steps (dt0.25_v0.025, default, dt1.0,
v0.1, v0.2) stay out of the ladder; where dt0.25_v0.025 and dt0.8_v0.025 both exist, their
difference is printed as the time step's effect at 0.025 m/s.

The forms fitted (each on the rungs with v <= --vmax, default 0.05 m/s; the 0.1 and 0.2 m/s
rungs are shown but not fitted)
------------------------------------------------------------------------------------------
  power       K_s(v) = K0_s + a_s v^p, one exponent p shared by the packings s of a metric, K0_s
              and a_s per packing: least squares on K_s / mean_s (every packing weighs the same),
              p on a grid 0.05-3 (step 0.01), K0_s, a_s linear at each p. This is the form the
              limit is quoted from. The relative noise sigma is the pooled residual,
              sqrt(SSE / (N - 2 S - 1)). K0's uncertainty: the least-squares standard error at
              the best p (with that sigma), combined in quadrature with the largest change of
              K0 over the exponents whose SSE lies within sigma^2 of the minimum (the profile of
              p; "p unbounded" where that range reaches the grid's end). No K0 is quoted where the
              best p is the grid's lowest (the steps between rungs do not shrink: the data show
              no limit) or, for the final contacts, where K0 exceeds a packing's contacts at the
              start of the push (the push only breaks contacts; such a limit is not physical).
  power_own_p the same with an exponent per packing (3 parameters on each packing's rungs).
  linear3     K = K0 + a v on the 3 slowest rungs, per packing (error from the pooled residual).
  richardson  the two slowest rungs v1 < v2 with the power form's p:
              K0 = K(v1) + (K(v1) - K(v2)) / ((v2 / v1)^p - 1).
  log         K = A + B ln v on the same rungs as power: no finite limit. Only its residual is
              used, as the test: a log form that fits as well as the power form means the data
              do not show K levelling off, and the limit rests on the form chosen.

Reported per metric and packing: K0 with its uncertainty (power), the other forms' K0, the
relative rms residual of each form, the slowest rung's distance from the limit
(100 (K(v_min) - K0) / K0, measured; and a v_min^p / K0 from the fit), the signed errors of
the presets fast (row fast), default (row dt0.8), reference (row reference) and accurate (row
a0_z0.3_v0.0125) against K0 (and,
always, against the slowest rung: while K falls with the wall speed, the smallest the error
against the limit can be), and the scatter of K0 between the packings (standard deviation and
range over the mean).

Also: the power form's exponent and K0 for the fit windows v <= 0.05, 0.025 and 0.0125 m/s (is
the limit a property of the data or of the window?), and the scatter of the slowest rung itself.

Outputs: the CSV (--csv), the Markdown tables on stdout (and in --md, or between the limit
markers of --doc), the plot (--plot; K against v on a log axis with the power fit and K0).
--no-write prints only.
Uses numpy and, for the plot, matplotlib (/usr/bin/python3).
"""
import argparse
import csv
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

METRICS = [("K_max", "K_max"), ("K_residual", "residual K"), ("contacts_end", "final contacts")]
PRESETS = [("fast", "fast"), ("default", "dt0.8"), ("reference", "reference"),
           ("accurate", "a0_z0.3_v0.0125")]  # preset, sweep row
# the loadings that follow equilibrium (params.loading), compared the same way
LOADINGS = [("adaptive", "adaptive_v0.1_u0.03"), ("stepwise", "stepwise_v0.05_s0.002")]
COMPARED = PRESETS + LOADINGS
LADDER_DT = 0.8
P_GRID = np.round(np.arange(0.05, 3.0 + 1e-9, 0.01), 2)
WINDOWS = (0.05, 0.025, 0.0125)  # the fit windows compared (fastest rung fitted, m/s)


def fnum(v, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return "%.*g" % (digits, v)


def write_csv(path, cols, rows, lineterminator="\r\n"):
    """rows (dicts) under the header cols; floats to 6 digits, missing cells empty"""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator=lineterminator)
        w.writerow(cols)
        for r in rows:
            w.writerow([fnum(r[c], 6) if isinstance(r.get(c), float) else r.get(c, "") for c in cols])


def put_in_doc(path, name, script, text):
    """text between <!-- BEGIN name --> and <!-- END name --> of the Markdown file path, after a
    line naming the command (script and this process's arguments) that made it"""
    with open(path) as f:
        doc = f.read()
    mb, me = "<!-- BEGIN %s -->" % name, "<!-- END %s -->" % name
    if mb not in doc or me not in doc:
        sys.exit("%s: %s has no %s markers" % (script, path, name))
    i, j = doc.index(mb) + len(mb), doc.index(me)
    cmd = "/usr/bin/python3 bench/accuracy/%s" % script + "".join(" " + a for a in sys.argv[1:])
    with open(path, "w") as f:
        f.write(doc[:i] + "\nGenerated by `%s`.\n\n" % cmd + text.strip() + "\n" + doc[j:])


def read_runs(paths):
    rows = {}
    for p in paths:
        with open(p) as f:
            for r in csv.DictReader(f):
                rows[(int(r["seed"]), r["setting"])] = r
    return rows


def is_ladder(r):
    """A run at the ladder's time step with no override but the wall speed."""
    if r.get("status") != "ok":
        return False
    keys = {t.partition("=")[0] for t in r.get("overrides", "").split()}
    return keys <= {"dt_safety", "wall_velocity"} and abs(float(r["dt_safety"]) - LADDER_DT) < 1e-12


def ladders(rows):
    """seed -> sorted list of (v, setting, row)"""
    out = {}
    for (seed, name), r in rows.items():
        if is_ladder(r):
            out.setdefault(seed, []).append((float(r["wall_velocity"]), name, r))
    for seed in out:
        out[seed].sort(key=lambda t: t[0])
        vs = [t[0] for t in out[seed]]
        if len(set(vs)) != len(vs):
            sys.exit("limit.py: seed %d has two ladder runs at one wall speed" % seed)
    return out


def lsq(A, y):
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ c
    return c, float(r @ r)


def fit_power(data):
    """data: seed -> (v, K) arrays. Shared p; returns dict with p, p range, sigma (relative) and,
    per seed, K0, a, u_K0, rms (relative)."""
    seeds = sorted(data)
    scale = {s: float(np.mean(data[s][1])) for s in seeds}
    n_tot = sum(len(data[s][0]) for s in seeds)
    dof = n_tot - 2 * len(seeds) - 1
    sse = []
    coef = []
    for p in P_GRID:
        tot, cs = 0.0, {}
        for s in seeds:
            v, K = data[s]
            A = np.vstack([np.ones_like(v), v ** p]).T
            c, e = lsq(A, K / scale[s])
            cs[s] = c
            tot += e
        sse.append(tot)
        coef.append(cs)
    sse = np.array(sse)
    i = int(np.argmin(sse))
    p = float(P_GRID[i])
    sigma = math.sqrt(sse[i] / dof) if dof > 0 else float("nan")
    inside = np.where(sse <= sse[i] + (sigma ** 2 if math.isfinite(sigma) else 0.0))[0]
    lo, hi = int(inside.min()), int(inside.max())
    out = {"p": p, "p_lo": float(P_GRID[lo]), "p_hi": float(P_GRID[hi]),
           "p_unbounded": lo == 0 or hi == len(P_GRID) - 1, "sigma_rel": sigma, "dof": dof,
           # the best p at the grid's lower end: K approaches no finite value the data can show
           "determined": i > 0, "why": "" if i > 0 else "p -> 0",
           "seeds": {}}
    for s in seeds:
        v, K = data[s]
        c = coef[i][s]
        A = np.vstack([np.ones_like(v), v ** p]).T
        cov = (sigma ** 2) * np.linalg.inv(A.T @ A) if math.isfinite(sigma) else np.full((2, 2), np.nan)
        u_stat = math.sqrt(cov[0, 0]) * scale[s]
        u_p = max(abs(coef[j][s][0] - c[0]) for j in inside) * scale[s]
        res = K / scale[s] - A @ c
        out["seeds"][s] = {"K0": c[0] * scale[s], "a": c[1] * scale[s], "u_stat": u_stat, "u_p": u_p,
                           "u": math.hypot(u_stat, u_p), "n": len(v),
                           "rms_rel": float(np.sqrt(np.mean(res ** 2))) / abs(c[0])}
    return out


def check_contacts(fit, lad):
    """A limit of the final contacts above the contacts at the start of the push (the packing's
    own) is not physical: the push only breaks contacts on the way to u/h = 0.15."""
    for s, f in fit["seeds"].items():
        start = [float(r["contacts_start"]) for _, _, r in lad[s] if r.get("contacts_start", "") != ""]
        if start and f["K0"] > min(start):
            fit["determined"], fit["why"] = False, "above the contacts at the start"


def fit_linear3(data):
    seeds = sorted(data)
    res = {}
    sse_rel, n_tot = 0.0, 0
    for s in seeds:
        v, K = data[s][0][:3], data[s][1][:3]
        A = np.vstack([np.ones_like(v), v]).T
        c, e = lsq(A, K)
        res[s] = {"K0": c[0], "a": c[1], "AtA_inv": np.linalg.inv(A.T @ A), "n": len(v),
                  "rms_rel": math.sqrt(e / len(v)) / abs(c[0])}
        sse_rel += e / c[0] ** 2
        n_tot += len(v)
    dof = n_tot - 2 * len(seeds)
    sigma = math.sqrt(sse_rel / dof) if dof > 0 else float("nan")
    for s in seeds:
        res[s]["u"] = sigma * abs(res[s]["K0"]) * math.sqrt(res[s]["AtA_inv"][0, 0])
    return res, sigma


def fit_log(data):
    res, sse_rel, n_tot = {}, 0.0, 0
    for s in sorted(data):
        v, K = data[s]
        A = np.vstack([np.ones_like(v), np.log(v)]).T
        c, e = lsq(A, K)
        m = float(np.mean(K))
        res[s] = {"A": c[0], "B": c[1], "rms_rel": math.sqrt(e / len(v)) / m,
                  "per_halving_rel": c[1] * math.log(2.0) / m}
        sse_rel += e / m ** 2
        n_tot += len(v)
    return res, math.sqrt(sse_rel / max(1, n_tot - 2 * len(data)))


def richardson(v, K, p, sigma_abs):
    r = v[1] / v[0]
    c = 1.0 / (r ** p - 1.0)
    K0 = K[0] + (K[0] - K[1]) * c
    return K0, sigma_abs * math.hypot(1.0 + c, c)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", action="append", default=None,
                    help="runs.csv of the sweep (repeatable; default docs/benchmarks_accuracy_runs.csv)")
    ap.add_argument("--vmax", type=float, default=0.05, help="fastest rung fitted [m/s] (default 0.05)")
    ap.add_argument("--csv", default=os.path.join(REPO, "docs", "benchmarks_accuracy_limit.csv"))
    ap.add_argument("--md", default=None, help="also write the Markdown tables here")
    ap.add_argument("--plot", default=os.path.join(REPO, "docs", "img", "benchmarks_limit.png"))
    ap.add_argument("--doc", default=None, help="put the tables between <!-- BEGIN limit --> and "
                    "<!-- END limit --> of this file (docs/performance.md)")
    ap.add_argument("--no-write", action="store_true", help="print the tables only")
    args = ap.parse_args()
    paths = args.runs or [os.path.join(REPO, "docs", "benchmarks_accuracy_runs.csv")]
    rows = read_runs(paths)
    lad = ladders(rows)
    seeds = sorted(lad)
    if not seeds:
        sys.exit("limit.py: no ladder runs (dt_safety %g) in %s" % (LADDER_DT, ", ".join(paths)))

    md = []
    md.append("Wall-speed ladder at dt_safety %g, fitted on v <= %g m/s (from %s):" % (
        LADDER_DT, args.vmax, ", ".join(os.path.relpath(p, REPO) for p in paths)))
    md.append("")
    for s in seeds:
        md.append("- seed %d: %s" % (s, ", ".join("%s (%g)" % (n, v) for v, n, _ in lad[s])))
    md.append("")

    def metric_data(key, vmax):
        """seed -> (v, K) of the rungs with v <= vmax"""
        data = {}
        for s in seeds:
            w = [(v, float(r[key])) for v, _, r in lad[s] if r.get(key, "") != "" and v <= vmax * (1 + 1e-9)]
            data[s] = (np.array([p[0] for p in w]), np.array([p[1] for p in w]))
        return data

    csv_rows, fits = [], {}
    for key, label in METRICS:
        full = metric_data(key, float("inf"))
        data = metric_data(key, args.vmax)
        pw = fit_power(data)
        if key == "contacts_end" and pw["determined"]:
            check_contacts(pw, lad)
        own = {s: fit_power({s: data[s]}) for s in seeds}
        li, li_sigma = fit_linear3(data)
        lg, lg_sigma = fit_log(data)
        for s in seeds:
            v, K = data[s]
            f = pw["seeds"][s]
            fo = own[s]["seeds"][s]
            rk0, rk0_u = richardson(v, K, pw["p"], pw["sigma_rel"] * float(np.mean(K)))  # sigma is relative to the mean
            vmin, kmin = v[0], K[0]
            preset_err = {}  # against K0 (with its uncertainty) and against the slowest rung
            for pname, row in COMPARED:
                r = rows.get((s, row))
                if r is not None and r.get("status") == "ok" and r.get(key, "") != "":
                    x = float(r[key])
                    e0 = (100.0 * (x - f["K0"]) / f["K0"], 100.0 * x * f["u"] / f["K0"] ** 2) \
                        if pw["determined"] else (float("nan"), float("nan"))
                    preset_err[pname] = e0 + (100.0 * (x - kmin) / kmin,)
            base = {"metric": key, "seed": s, "n_rungs": len(v), "v_fit_max": args.vmax,
                    "slowest_v": vmin, "slowest_value": kmin}
            for form, K0, u, rms, p in [
                    ("power", f["K0"], f["u"], f["rms_rel"], pw["p"]),
                    ("power_own_p", fo["K0"], fo["u"], fo["rms_rel"], own[s]["p"]),
                    ("linear3", li[s]["K0"], li[s]["u"], li[s]["rms_rel"], 1.0),
                    ("richardson", rk0, rk0_u, float("nan"), pw["p"]),
                    ("log", float("nan"), float("nan"), lg[s]["rms_rel"], float("nan"))]:
                row = dict(base)
                row.update({"form": form, "exponent_p": p, "K0": K0, "K0_unc": u,
                            "rms_rel_pct": 100.0 * rms,
                            "slowest_dist_pct": 100.0 * (kmin - K0) / K0 if math.isfinite(K0) else float("nan")})
                if form in ("power", "power_own_p"):
                    fit = pw if form == "power" else own[s]
                    ff = f if form == "power" else fo
                    row.update({"p_lo": fit["p_lo"], "p_hi": fit["p_hi"], "sigma_rel_pct": 100.0 * fit["sigma_rel"],
                                "limit_determined": "yes" if fit["determined"] else "no: " + fit["why"],
                                "slowest_fit_dist_pct": 100.0 * ff["a"] * vmin ** fit["p"] / ff["K0"],
                                # K(v) = K0 + coef_a v^p [v in m/s]: the bias of any wall speed
                                # in the fitted range (api/k_error.cc reads it)
                                "coef_a": ff["a"]})
                if form == "power":
                    for pname, _ in COMPARED:
                        if pname in preset_err:
                            row["err_%s_pct" % pname] = preset_err[pname][0]
                            row["err_%s_unc_pct" % pname] = preset_err[pname][1]
                            row["err_%s_slowest_pct" % pname] = preset_err[pname][2]
                if form == "log":
                    row["log_per_halving_pct"] = 100.0 * lg[s]["per_halving_rel"]
                csv_rows.append(row)
        k0 = np.array([pw["seeds"][s]["K0"] for s in seeds])
        mean = float(np.mean(k0))
        std = float(np.std(k0, ddof=1)) if len(k0) > 1 else float("nan")
        csv_rows.append({"metric": key, "seed": "scatter", "form": "power", "K0": mean, "K0_unc": std,
                         "limit_determined": "yes" if pw["determined"] else "no: " + pw["why"],
                         "scatter_std_pct": 100.0 * std / mean,
                         "scatter_range_pct": 100.0 * (float(k0.max()) - float(k0.min())) / mean})
        # the same scatter of the measured values at the slowest rung common to every packing
        vmin = max(float(data[s][0][0]) for s in seeds)
        ks = np.array([float(data[s][1][np.argmin(abs(data[s][0] - vmin))]) for s in seeds])
        ms, ss = float(np.mean(ks)), float(np.std(ks, ddof=1)) if len(ks) > 1 else float("nan")
        csv_rows.append({"metric": key, "seed": "scatter", "form": "slowest_rung", "slowest_v": vmin,
                         "slowest_value": ms, "K0_unc": ss, "scatter_std_pct": 100.0 * ss / ms,
                         "scatter_range_pct": 100.0 * (float(ks.max()) - float(ks.min())) / ms})
        fits[key] = {"pw": pw, "full": full, "own": own, "mean": mean, "std": std}

    def get(key, s, form):
        return next(x for x in csv_rows if x["metric"] == key and x["seed"] == s and x["form"] == form)

    # Markdown: the limit per packing (the power form, p shared by the packings)
    md.append("| metric | seed | K0 | p, shared (range) | rms residual [%] | slowest rung: v [m/s], value | slowest rung from K0 [%]: measured / fit |")
    md.append("| --- | --- | --- | --- | --- | --- | --- |")
    for key, label in METRICS:
        pw = fits[key]["pw"]
        for s in seeds:
            pr = get(key, s, "power")
            prange = "%.2f (%.2f-%.2f%s)" % (pw["p"], pw["p_lo"], pw["p_hi"], ", unbounded" if pw["p_unbounded"] else "")
            if pw["determined"]:
                md.append("| %s | %d | %s ± %s | %s | %.1f | %g, %s | %+.1f / %+.1f |" % (
                    label, s, fnum(pr["K0"]), fnum(pr["K0_unc"], 2), prange, pr["rms_rel_pct"],
                    pr["slowest_v"], fnum(pr["slowest_value"]), pr["slowest_dist_pct"], pr["slowest_fit_dist_pct"]))
            else:
                md.append("| %s | %d | not determined (%s: %s) | %s | %.1f | %g, %s | - |" % (
                    label, s, pw["why"], fnum(pr["K0"]), prange, pr["rms_rel_pct"], pr["slowest_v"], fnum(pr["slowest_value"])))
        sc, sl = get(key, "scatter", "power"), get(key, "scatter", "slowest_rung")
        md.append("| %s | between packings | %s | | pooled sigma %.1f%% | mean %s, std %.0f%%, range %.0f%% | |" % (
            label, "mean %s, std %s (%.0f%%), range %.0f%% of the mean" % (
                fnum(fits[key]["mean"]), fnum(fits[key]["std"], 3), sc["scatter_std_pct"], sc["scatter_range_pct"])
            if pw["determined"] else "-", 100.0 * pw["sigma_rel"], fnum(sl["slowest_value"]),
            sl["scatter_std_pct"], sl["scatter_range_pct"]))
    md.append("")
    # Markdown: the forms against each other
    md.append("| metric | seed | rms residual [%]: power / own p / linear3 / log | K0: power / own p (p) / linear3 / Richardson | log form: change per halving [%] |")
    md.append("| --- | --- | --- | --- | --- |")
    for key, label in METRICS:
        for s in seeds:
            pr, po, lr, rr, gr = (get(key, s, f) for f in ("power", "power_own_p", "linear3", "richardson", "log"))
            md.append("| %s | %d | %.1f / %.1f / %.1f / %.1f | %s / %s (%.2f%s) / %s / %s | %+.1f |" % (
                label, s, pr["rms_rel_pct"], po["rms_rel_pct"], lr["rms_rel_pct"], gr["rms_rel_pct"],
                fnum(pr["K0"]), fnum(po["K0"]), po["exponent_p"], "" if po["limit_determined"] == "yes" else ", " + po["limit_determined"][4:],
                fnum(lr["K0"]), fnum(rr["K0"]), gr["log_per_halving_pct"]))
    md.append("")
    # Markdown: the fit window
    md.append("| metric | fitted rungs | p, shared (range) | K0: " + " / ".join("seed %d" % s for s in seeds) + " | pooled sigma [%] |")
    md.append("| --- | --- | --- | --- | --- |")
    for key, label in METRICS:
        for vmax in WINDOWS:
            fw = fit_power(metric_data(key, vmax))
            if key == "contacts_end" and fw["determined"]:
                check_contacts(fw, lad)
            k0s = " / ".join(fnum(fw["seeds"][s]["K0"]) + " ± " + fnum(fw["seeds"][s]["u"], 2) for s in seeds) \
                if fw["determined"] else "not determined (%s: %s)" % (
                    fw["why"], " / ".join(fnum(fw["seeds"][s]["K0"]) for s in seeds))
            md.append("| %s | v <= %g m/s (%d) | %.2f (%.2f-%.2f%s) | %s | %.1f |" % (
                label, vmax, len(metric_data(key, vmax)[seeds[0]][0]), fw["p"], fw["p_lo"], fw["p_hi"],
                ", unbounded" if fw["p_unbounded"] else "", k0s, 100.0 * fw["sigma_rel"]))
    md.append("")
    # Markdown: the presets against the limit and against the slowest rung
    md.append("| preset or loading (sweep row) | metric | against K0: " + " / ".join("seed %d" % s for s in seeds)
              + " (median) | against the slowest rung: " + " / ".join("seed %d" % s for s in seeds)
              + " (median) | push, one thread (median) |")
    md.append("| --- | --- | --- | --- | --- |")
    for pname, row in COMPARED:
        for key, label in METRICS:
            xs = [get(key, s, "power") for s in seeds]
            if any("err_%s_pct" % pname not in x for x in xs):
                continue
            e = [x["err_%s_pct" % pname] for x in xs]
            eu = [x["err_%s_unc_pct" % pname] for x in xs]
            es = [x["err_%s_slowest_pct" % pname] for x in xs]
            k0 = (" / ".join("%+.0f ± %.0f" % (a, b) for a, b in zip(e, eu)) + " (%+.0f%%)" % float(np.median(e))) \
                if fits[key]["pw"]["determined"] else "-"
            times = [float(rows[(s, row)]["push_wall_s"]) for s in seeds
                     if (s, row) in rows and rows[(s, row)].get("push_wall_s", "") != ""]
            md.append("| %s (%s) | %s | %s | %s (%+.0f%%) | %s |" % (
                pname, row, label, k0, " / ".join("%+.0f" % x for x in es), float(np.median(es)),
                "%.0f s" % float(np.median(times)) if times else "-"))
    md.append("")
    # the time step at 0.025 m/s
    dt_notes = []
    for s in seeds:
        a, b = rows.get((s, "dt0.25_v0.025")), rows.get((s, "dt0.8_v0.025"))
        if a and b and a.get("status") == "ok" and b.get("status") == "ok":
            dt_notes.append("seed %d: %s" % (s, ", ".join(
                "%s %+.1f%%" % (label, 100.0 * (float(a[k]) - float(b[k])) / float(b[k])) for k, label in METRICS)))
    if dt_notes:
        md.append("The time step at 0.025 m/s (row dt0.25_v0.025 against dt0.8_v0.025): " + "; ".join(dt_notes) + ".")
        md.append("")
    text = "\n".join(md)
    sys.stdout.write(text)

    if args.no_write:
        return 0
    cols = ["metric", "seed", "form", "limit_determined", "exponent_p", "p_lo", "p_hi", "K0", "K0_unc", "n_rungs", "v_fit_max",
            "rms_rel_pct", "sigma_rel_pct", "slowest_v", "slowest_value", "slowest_dist_pct",
            "slowest_fit_dist_pct", "coef_a", "log_per_halving_pct"] + \
           ["err_%s%s_pct" % (p, u) for p, _ in COMPARED for u in ("", "_unc", "_slowest")] + \
           ["scatter_std_pct", "scatter_range_pct"]
    write_csv(args.csv, cols, csv_rows)
    sys.stderr.write("limit.py: %s\n" % args.csv)
    if args.md:
        with open(args.md, "w") as f:
            f.write(text)
    if args.doc:
        put_in_doc(args.doc, "limit", "limit.py", text)
        sys.stderr.write("limit.py: the tables in %s\n" % args.doc)
    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            sys.stderr.write("limit.py: no matplotlib, no plot\n")
            return 0
        fig, axes = plt.subplots(1, len(METRICS), figsize=(5.2 * len(METRICS), 4.2))
        colors = ["C0", "C1", "C2", "C3", "C4", "C5"]
        for ax, (key, label) in zip(axes, METRICS):
            pw, full = fits[key]["pw"], fits[key]["full"]
            for j, s in enumerate(seeds):
                v, K = full[s]
                c = colors[j % len(colors)]
                inw = v <= args.vmax * (1 + 1e-9)
                ax.plot(v[inw], K[inw], "o", color=c, label="seed %d" % s)
                ax.plot(v[~inw], K[~inw], "o", mfc="none", color=c)
                f = pw["seeds"][s]
                vv = np.geomspace(v.min() / 8.0, args.vmax, 100)
                ax.plot(vv, f["K0"] + f["a"] * vv ** pw["p"], "-", color=c, lw=1)
                if pw["determined"]:
                    ax.axhline(f["K0"], color=c, ls="--", lw=0.8)
                    ax.axhspan(f["K0"] - f["u"], f["K0"] + f["u"], color=c, alpha=0.12)
            ax.set_xscale("log")
            ax.set_xlabel("wall speed v [m/s]")
            ax.set_ylabel(label)
            ax.set_title("%s: K0 + a v^p, p = %.2f (%s)" % (
                label, pw["p"], "dashed: K0 ± u" if pw["determined"] else "no K0, see the table"), fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle("The quasi-static limit per packing (open: rungs not fitted, v > %g m/s)" % args.vmax, fontsize=10)
        fig.tight_layout()
        os.makedirs(os.path.dirname(os.path.abspath(args.plot)), exist_ok=True)
        fig.savefig(args.plot, dpi=110)
        sys.stderr.write("limit.py: %s\n" % args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
