#!/usr/bin/python3
"""Writes docs/validation.md: demd runs of the seed scene against the paper's reported values.

    /usr/bin/python3 scripts/validation.py RUN_DIR [RUN_DIR ...] [--out docs/validation.md]

Each RUN_DIR is the output folder of `dem run` (or data/jobs/ID of the daemon). Everything in
the table is read from the run's files (summary.json, series.json, frames/); nothing is typed in.
"""
import argparse
import json
import math
import os
import statistics
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def touching(frame_dir, n):
    """Flags of the grains with at least one contact in the frame (grains thrown off the free
    surface, or rolling down it alone, have none)."""
    c = load(os.path.join(frame_dir, "contacts.json"))
    t = [False] * n
    for i, j in zip(c["i"], c["j"]):
        t[i] = t[j] = True
    return t


def inside_windows(e, parts, touch):
    """Flags of the grid windows that measure the body: windows that reach above the local free
    surface count air as void, so a window is kept only when it lies wholly below the top of the
    grains in contact (max y + r) over its own width, and holds at least half the median number
    of grain centres."""
    cmin = 0.5 * statistics.median([c for c in e["counts"] if c > 0])
    nx, ny, win = e["nx"], e["ny"], e["window"]
    (ox, oy), (sx, sy) = e["origin"], e["spacing"]
    # the top of the grains in bins of the grid's stride, then over each window column's width
    x0 = ox - win / 2
    nb = int(math.ceil((nx - 1) * sx / sx + win / sx)) + 1
    top = [-math.inf] * nb
    for x, y, r, tc in zip(parts["x"], parts["y"], parts["r"], touch):
        if not tc:
            continue
        b = int(math.floor((x - x0) / sx))
        if 0 <= b < nb:
            top[b] = max(top[b], y + r)
    span = max(1, int(round(win / sx)))
    col_top = []
    for ix in range(nx):
        b0 = int(round((ox + ix * sx - win / 2 - x0) / sx))
        col_top.append(max(top[max(0, b0):min(nb, b0 + span)], default=-math.inf))
    keep = [oy + iy * sy + win / 2 <= col_top[ix] for iy in range(ny) for ix in range(nx)]
    return [k and c >= cmin for k, c in zip(keep, e["counts"])]


def metrics(run):
    s = load(os.path.join(run, "summary.json"))
    job = load(os.path.join(run, "job.json"))
    ser = load(os.path.join(run, "series.json"))
    cols = ser["columns"]
    rows = ser["rows"]
    col = {c: [r[k] for r in rows] for k, c in enumerate(cols)}
    idx = load(os.path.join(run, "frames", "index.json"))
    last = idx[-1]
    d = os.path.join(run, "frames", "%06d" % last["frame"])
    parts = load(os.path.join(d, "particles.json"))
    m = {}
    m["d50_mm"] = job["params"]["d50"] * 1000
    m["wall_velocity"] = job["params"]["wall_velocity"]
    m["dt_safety"] = job["numerics"]["dt_safety"]
    m["mass_scaling"] = job["numerics"].get("mass_scaling", 1.0)
    m["settle_g"] = job["params"]["settle_gravity_factor"]
    m["grains"] = s["settle"].get("grains", s["particles"])
    m["e0_3d"] = s["settle"]["e0_3d"]
    m["e0_2d"] = s["settle"]["e0_2d"]
    m["height_m"] = s["settle"]["height_m"]
    m["u_peak"] = s["u_over_h_at_K_max"]
    m["K_max"] = s["K_max"]
    # null where the push ended before the residual window (summary's K_residual_reason)
    m["K_res"] = s["K_residual"] if s["K_residual"] is not None else float("nan")
    m["drop_pct"] = 100 * (s["K_max"] - m["K_res"]) / s["K_max"] if s["K_max"] > 0 else 0
    # K smoothed over u/h windows of 0.005 (the spikes are single force-chain events)
    u, K = col["u_over_h"], col["K"]
    win = 0.005
    smooth = []
    for c in [i * win for i in range(int(max(u) / win) + 1)]:
        sel = [k for uu, k in zip(u, K) if c - win / 2 <= uu < c + win / 2]
        if sel:
            smooth.append((c, statistics.mean(sel)))
    if smooth:
        c, k = max(smooth, key=lambda t: t[1])
        m["u_peak_smooth"], m["K_max_smooth"] = c, k
    # how fast K is mobilised: K at rest (the first sample, u = 0) and the u/h where the raw K
    # first reaches 80% of its mean over u/h 0.02-0.15 (the paper's K hardens up to its peak at
    # u/h = 0.03)
    m["K_rest"] = K[0] if K else float("nan")
    plateau = [k for uu, k in zip(u, K) if 0.02 <= uu <= 0.15 and k is not None]
    if plateau:
        target = 0.8 * statistics.mean(plateau)
        m["u_mobilised"] = next((uu for uu, k in zip(u, K) if k is not None and k >= target), float("nan"))
    sh = last.get("shear", {})
    cz = sh.get("curved", {})
    m["zone_found"] = cz.get("found", False)
    m["zone_incl"] = cz.get("inclination_deg", 0)
    m["zone_thick_d50"] = cz.get("thickness_d50", 0)
    m["zone_fwhm_d50"] = cz.get("thickness_fwhm_d50", float("nan"))
    m["zone_peak_deg"] = cz.get("profile_peak_deg", float("nan"))
    rz = sh.get("radial", {})
    m["radial_found"] = rz.get("found", False)
    m["radial_incl"] = rz.get("inclination_to_vertical_deg", 0)
    om = parts["omega_deg"]
    touch = touching(d, len(om))
    # grains much faster than the wall in the last frame (thrown off or rolling down the surface)
    sp = [math.hypot(vx, vy) for vx, vy in zip(parts["vx"], parts["vy"])]
    vw = job["params"]["wall_velocity"]
    m["n_fast"] = sum(1 for v in sp if v > 4 * vw)
    m["max_speed_ratio"] = max(sp) / vw if sp and vw > 0 else 0
    m["max_rot"] = max((abs(w) for w, tc in zip(om, touch) if tc), default=0)
    m["in_shear"] = sum(1 for w in om if abs(w) > 5)
    # void ratio inside (|omega^c| > 5 deg) and outside the shear zones, from the grids
    try:
        e = load(os.path.join(d, "void_ratio.json"))
        w = load(os.path.join(d, "rotation.json"))
        ok = inside_windows(e, parts, touch)
        ins = [ev for ev, wv, k in zip(e["values"], w["values"], ok) if k and abs(wv) > 5]
        out = [ev for ev, wv, k in zip(e["values"], w["values"], ok) if k and abs(wv) <= 5]
        m["e_zone_max"] = max(ins) if ins else float("nan")
        m["e_zone_mean"] = statistics.mean(ins) if ins else float("nan")
        m["e_out"] = statistics.median(out) if out else float("nan")
        m["omega_c_max"] = max(abs(v) for v, k in zip(w["values"], ok) if k)
    except (OSError, ValueError):
        pass
    # the same window measure on the settled packing (frame 0), against the whole-body e0
    try:
        d0 = os.path.join(run, "frames", "%06d" % idx[0]["frame"])
        e = load(os.path.join(d0, "void_ratio.json"))
        p0 = load(os.path.join(d0, "particles.json"))
        ok0 = inside_windows(e, p0, touching(d0, len(p0["x"])))
        m["e_settled_windows"] = statistics.median([v for v, k in zip(e["values"], ok0) if k])
    except (OSError, ValueError, IndexError):
        pass
    c0, c1 = s["contacts_start"], s["contacts_end"]
    m["contacts_start"], m["contacts_end"] = c0, c1
    m["contacts_fall_pct"] = 100 * (c0 - c1) / c0 if c0 else 0
    v = sh.get("vortices", {})
    m["vortices"] = v.get("count", 0)
    m["vortices_acw"] = v.get("anticlockwise", 0)
    m["wall_s"] = s["wall_s"]
    # throughput of the push phase from the series (steps and wall time of its first and last
    # rows; analysis and output included), over all grains of the model as the benchmarks count
    st, wt = col["step"], col["wall_time"]
    if len(st) > 1 and wt[-1] > wt[0]:
        m["push_pps"] = (st[-1] - st[0]) * s["particles"] / (wt[-1] - wt[0])
    m["threads"] = s.get("threads", 0)
    m["steps"] = s["steps"]
    m["inertial"] = s.get("inertial_number", 0)
    m["boundary"] = job["params"]["boundary"]
    m["clearance"] = job["params"].get("wall_grain_clearance", "")
    return m


def fmt(v, p=3):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return ("%." + str(p) + "g") % v
    return str(v)


ROWS = [
    ("u/h at K_max (raw series)", "u_peak", "0.03"),
    ("u/h at K_max (K averaged over 0.005 of u/h)", "u_peak_smooth", "0.03"),
    ("K_max (raw)", "K_max", "higher for larger d50 (Fig. 2; value not in the text)"),
    ("K_max (averaged over 0.005 of u/h)", "K_max_smooth", "-"),
    ("residual K (mean over u/h 0.10-0.15)", "K_res", "-"),
    ("K at rest (u = 0)", "K_rest", "-"),
    ("u/h where K first reaches 80% of its mean over u/h 0.02-0.15", "u_mobilised", "- (K hardens up to its peak at 0.03)"),
    ("post-peak drop of K [%]", "drop_pct", "softening to an asymptote"),
    ("curved shear zone found", "zone_found", "yes"),
    ("curved zone inclination to the horizontal [deg] (best path, also when not found)", "zone_incl", "about 40"),
    ("curved zone thickness [d50] (width above 5 deg across the best path)", "zone_thick_d50", "about 10 (d50 = 5 mm)"),
    ("curved zone thickness at half the profile's height (FWHM) [d50]", "zone_fwhm_d50", "-"),
    ("curved zone profile peak, median across the path [deg]", "zone_peak_deg", "-"),
    ("radial zone found", "radial_found", "d50 = 1-2 mm only"),
    ("radial zone inclination to the vertical [deg]", "radial_incl", "30 (2 mm), 50 (1 mm)"),
    ("max grain rotation |omega| [deg] (grains in contact)", "max_rot", "about 75"),
    ("grains faster than 4 x the wall, last frame / fastest grain [x wall speed]", ("n_fast", "max_speed_ratio"), "-"),
    ("max resultant rotation |omega^c| [deg]", "omega_c_max", "45 (d50 = 5 mm)"),
    ("max void ratio in the zone (3D def.)", "e_zone_max", "about 0.74"),
    ("mean void ratio in the zone (3D def.)", "e_zone_mean", "-"),
    ("median void ratio outside the zones (3D def.)", "e_out", "0.63-0.65"),
    ("initial void ratio e0 (3D def., layer depth d50)", "e0_3d", "0.625"),
    ("median window void ratio of the settled packing (3D def., frame 0)", "e_settled_windows", "-"),
    ("initial void ratio e0 (2D def., areas)", "e0_2d", "0.625 (definition not given)"),
    ("contacts at start", "contacts_start", "-"),
    ("contacts at the end", "contacts_end", "-"),
    ("fall of the contact number start -> end [%]", "contacts_fall_pct", "about 10 (d50 = 1 mm)"),
    ("vortices along the zone (count / anticlockwise)", None, "3 at d50 = 5 mm, anticlockwise"),
    ("grains", "grains", "2600 / 15600 / 62600"),
    ("settled height [m]", "height_m", "0.2"),
    ("inertial number of the push", "inertial", "quasi-static"),
    ("steps", "steps", "-"),
    ("wall time [s]", "wall_s", "14 and 30 days (2 and 1 mm)"),
    ("push throughput [particle-steps/s] (series, analysis included) / engine threads", ("push_pps", "threads"), "-"),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", default="docs/validation.md")
    ap.add_argument("--notes", default="", help="a Markdown file appended after the table")
    a = ap.parse_args()
    ms = [metrics(r) for r in a.runs]
    lines = ["# Validation: the seed scene against the paper", "",
             "Generated by `/usr/bin/python3 scripts/validation.py " + " ".join(a.runs) + "`;",
             "each column is one run (its folder and job are named below). Paper values are those",
             "given in the text of the seed paper (its figures are not available to us).",
             "`scripts/validation.sh` reruns every run and writes this page (`DEMD_VALIDATION_D1=1` adds",
             "the 1 mm run); the notes after the table come from `docs/validation_notes.md`.", ""]
    head = "| quantity | paper | " + " | ".join("run %d" % (k + 1) for k in range(len(ms))) + " |"
    lines += [head, "|" + " --- |" * (2 + len(ms))]
    for name, key, paper in ROWS:
        if key is None:
            vals = ["%d / %d" % (m["vortices"], m["vortices_acw"]) for m in ms]
        elif isinstance(key, tuple):
            vals = [" / ".join(fmt(m.get(k, float("nan"))) for k in key) for m in ms]
        else:
            vals = [fmt(m.get(key, float("nan"))) for m in ms]
        lines.append("| %s | %s | %s |" % (name, paper, " | ".join(vals)))
    lines += ["", "Runs:", ""]
    for k, (r, m) in enumerate(zip(a.runs, ms)):
        lines.append("- run %d: `%s` (d50 = %g mm, wall %g m/s, dt_safety %g, mass scaling %g, "
                     "deposition at %g g, boundary %s, wall-grain clearance %s d50)"
                     % (k + 1, r, m["d50_mm"], m["wall_velocity"], m["dt_safety"],
                        m["mass_scaling"], m["settle_g"], m["boundary"], m["clearance"]))
    if a.notes and os.path.exists(a.notes):
        lines += ["", open(a.notes).read().rstrip()]
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("validation.py: wrote", a.out, file=sys.stderr)


if __name__ == "__main__":
    main()
