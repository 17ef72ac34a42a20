#!/usr/bin/python3
"""sweep.py: run time against error for the seed scene (docs/performance.md, "Run time against error").

    /usr/bin/python3 bench/accuracy/sweep.py [--dem build/server/dem] [--out bench/accuracy/out]
        [--seeds 1,2,3] [--settings reference,dt0.8,...] [--jobs 2] [--quick] [--report-only]
        [--list] [--retry-failed] [--u-end 0.15] [--resettle-time 1e-6] [--d50 5|2|1]

What is run
-----------
For every seed s, ONE settling run: the default d50 = 5 mm earth-pressure job (--d50 2 or 1: the
paper's 15,600- or 62,600-grain scene instead; generation,
deposition at settle_gravity_factor x g, equilibrium at 1 g, trimming to the wall height) with a
negligible push (u_over_h_end 1e-4) and only frame 0 (the settled packing). Its frame 0 (free
grains only; the runner adds the rough bottom row and the wall column itself) is written to
OUT/packings/seed<s>.csv (x,y,z,r, shortest round-trip numbers, so the doubles are exact).

Then every setting of the SETTINGS table pushes the wall from that same packing
(params.packing = the CSV). The runner always settles a given packing again before the push;
so that every setting of a seed starts from the same grains, the push jobs set
settle_gravity_factor 1 (no deposition stage), trim_to_height false (the packing was trimmed
already; trimming again could remove different grains per setting) and settle_max_time
--resettle-time (default 1e-6 s: the settling loop then stops after its first chunk of
guard_interval = 100 steps). The largest displacement between the CSV and the run's frame 0 is
reported per run (frame0_max_disp_d50) to show how identical the start really is. What is lost
in the CSV is the contact history (tangential springs) and the velocities: every setting starts
with zero tangential forces and lets them build up in its own first steps, with its own numerics.
So the error measured is the error of the push numerics; the scatter between packings is measured
separately, as the spread of the reference setting over the seeds.

Each job runs with numerics.threads = 1; --jobs N runs at a time (default 2, for the 2-core
machine; use --jobs 1 for the cleanest timings: two runs at once share memory bandwidth).

Metrics (per run)
-----------------
  push_wall_s     wall time of the push: summary wall_s minus the series' first wall_time (the
                  series' first row is recorded at the start of the push, after setup and the
                  re-settling); the re-settling is in settle_wall_s; job_wall_s is the whole
                  `dem run` process as timed here (including writing result.h5).
  push_steps      engine steps of the push (summary steps minus settle steps).
  K_max_raw       the largest sampled K (= summary K_max), K = 2 E_h / (gamma h^2 d50).
  K_max           the largest value of the averaged K: Kavg(u_i) = mean of the K samples with
                  |u_j - u_i| <= W/2, W = 0.005 u/h (--k-window), taken only at samples u_i whose
                  whole window lies inside the series (u_0 + W/2 <= u_i <= u_end - W/2).
  u_at_K_max      u/h of that maximum (of the averaged K).
  K_residual      mean K over the samples with 0.10 <= u/h <= 0.15 (--residual; the runner's
                  K_residual uses the same window).
  incl_curved_deg fitted inclination of the curved shear zone in the last frame (u/h = end),
                  summary shear_final.curved.inclination_deg (0/absent when not found).
  thick_curved_d50 its thickness in d50.
  chord_curved_deg the inclination of its chord (shear_final.curved.chord_inclination_deg).
  incl_radial_deg the radial zone's inclination to the vertical (reported, no error computed).
  contacts_end    the contact number at the end of the push (series contacts, last row).
Errors are against the reference setting of the SAME seed: relative in % (signed,
100 (x - x_ref) / |x_ref|) for K_max, K_max_raw, K_residual, thickness and contacts; absolute for
u_at_K_max (u/h) and the inclinations (degrees), and also relative in % for the inclination
(err_incl_rel_pct, for a criterion of 3 % on the inclination).

Outputs (in OUT, default bench/accuracy/out; --quick: bench/accuracy/out/quick; --d50 2 or 1:
bench/accuracy/out/d50_2mm or d50_1mm, which run_sweep.sh does not copy into docs/)
-------------------------------------------------------------------------------
  runs.csv        one row per run: seed, setting, overrides, times, metrics, signed errors
  settle.csv      one row per seed: settling time (wall, simulated, steps), grains, e0
  summary.csv     one row per setting: median push time, median and max |error| over the seeds,
                  and (row "scatter_between_seeds") the std and range of the reference over seeds
  pareto.png      run time against error, Pareto front highlighted: the main panel has
                  y = max over seeds of max(|dK_max| %, |d inclination| %); one panel per metric
  table.md        the Markdown table for docs/performance.md
  runs/seed<s>/<setting>/   each run's job (request.json), summary.json, series.json, result.h5
Resumable: a run whose summary.json exists and whose stamp.txt (its job, and for a push the sha1
of its packing CSV) equals what it would run now is not run again (a changed setting or a
re-settled packing reruns); a failed run (error.txt) is skipped unless --retry-failed; --rerun
runs everything again (after an engine change). --report-only only (re)builds the outputs.

Overrides given as literal JSON paths (e.g. params.material.E_c of the softer-contact settings)
apply to the pushes only: the packing is settled once, with the scene's own values, and each
push re-settles it for --resettle-time with its own (a softer push starts with its grains sinking
into each other; frame0_max_disp_d50 shows by how much).

Uses only the standard library plus numpy, matplotlib and h5py from Debian (/usr/bin/python3).
"""
import argparse
import concurrent.futures as cf
import csv
import datetime
import hashlib
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import time

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

try:
    import h5py
except ImportError:  # pragma: no cover
    h5py = None

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

# --------------------------------------------------------------------------------------------
# The settings: name -> (overrides, note). Keys: "dt_safety", "wall_velocity" [m/s],
# "mass_scaling", "skin_rmean" (Verlet skin as a multiple of the model's mean radius, the
# engine's own default being 0.3), or any JSON path "numerics.x" / "params.x" given literally.
# A setting not naming dt_safety / wall_velocity gets the sweep's base 0.5 / 0.05 m/s (the row
# "dt0.5"; the default preset is dt_safety 0.8, the row "dt0.8")
# (always written explicitly, so the accuracy presets never fill them in).
# The first entry is the reference: the most refined setting, the one errors are measured from.
SETTINGS = [
    ("reference", {"dt_safety": 0.8, "wall_velocity": 0.0125}, "reference preset (0.0125 m/s)"),
    ("dt0.25_v0.025", {"dt_safety": 0.25, "wall_velocity": 0.025}, "time step and wall velocity"),
    ("dt0.5", {"dt_safety": 0.5, "wall_velocity": 0.05}, "time step 0.5 at the default wall (no preset; the default preset is dt0.8)"),
    ("dt0.8", {"dt_safety": 0.8, "wall_velocity": 0.05}, "time step (the default preset)"),
    ("dt1.0", {"dt_safety": 1.0, "wall_velocity": 0.05}, "time step"),
    ("v0.1", {"dt_safety": 0.5, "wall_velocity": 0.1}, "wall velocity"),
    ("v0.2", {"dt_safety": 0.5, "wall_velocity": 0.2}, "wall velocity"),
    ("ms10", {"dt_safety": 0.5, "wall_velocity": 0.05, "mass_scaling": 10}, "mass scaling"),
    ("ms100", {"dt_safety": 0.5, "wall_velocity": 0.05, "mass_scaling": 100}, "mass scaling"),
    ("skin0.1", {"dt_safety": 0.5, "wall_velocity": 0.05, "skin_rmean": 0.1}, "neighbour-list skin"),
    ("skin0.6", {"dt_safety": 0.5, "wall_velocity": 0.05, "skin_rmean": 0.6}, "neighbour-list skin"),
    ("fast", {"dt_safety": 0.8, "wall_velocity": 0.1}, "fast preset"),
    ("dt0.8_v0.2", {"dt_safety": 0.8, "wall_velocity": 0.2}, "combined"),
    ("dt0.8_v0.2_ms10", {"dt_safety": 0.8, "wall_velocity": 0.2, "mass_scaling": 10}, "combined"),
    ("v0.1_ms10", {"dt_safety": 0.5, "wall_velocity": 0.1, "mass_scaling": 10}, "combined"),
    ("dt0.8_v0.1_ms10", {"dt_safety": 0.8, "wall_velocity": 0.1, "mass_scaling": 10}, "combined"),
    # slower than the reference: their "error" is the reference's own distance from a slower push
    ("v0.00625", {"dt_safety": 0.8, "wall_velocity": 0.00625}, "slower than the reference (convergence check)"),
    ("v0.003125", {"dt_safety": 0.8, "wall_velocity": 0.003125}, "slower than the reference (convergence check)"),
    ("v0.0015625", {"dt_safety": 0.8, "wall_velocity": 0.0015625}, "slower than the reference (convergence check)"),
    ("v0.00078125", {"dt_safety": 0.8, "wall_velocity": 0.00078125}, "slower than the reference (convergence check)"),
    # the wall-speed ladder at one time step (dt_safety 0.8; bench/accuracy/limit.py): 0.2, 0.1
    # (fast), 0.05 (dt0.8), 0.025 (this row), 0.0125 (reference) and the slower rows above
    ("dt0.8_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025}, "wall-speed ladder at dt_safety 0.8"),
    # softer contacts (params.material.E_c below the scene's 0.3 GPa): the time step grows as
    # sqrt(1 / E_c), the inertial number stays; the stiffness number E_c / (2p) falls
    ("soft3", {"dt_safety": 0.8, "wall_velocity": 0.0125, "params.material.E_c": 1e8}, "contact stiffness"),
    ("soft10", {"dt_safety": 0.8, "wall_velocity": 0.0125, "params.material.E_c": 3e7}, "contact stiffness"),
    ("soft30", {"dt_safety": 0.8, "wall_velocity": 0.0125, "params.material.E_c": 1e7}, "contact stiffness"),
    ("soft100", {"dt_safety": 0.8, "wall_velocity": 0.0125, "params.material.E_c": 3e6}, "contact stiffness"),
    ("soft10_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "params.material.E_c": 3e7}, "contact stiffness, default wall"),
    # loadings that follow equilibrium (params.loading, docs/physics.md "Loading"): the wall's
    # speed set from the unbalanced-force ratio, or steps held until the body is in balance
    ("adaptive_v0.1_u0.03", {"dt_safety": 0.8, "wall_velocity": 0.1, "params.loading.mode": "adaptive",
                             "params.loading.unbalanced": 0.03}, "loading: adaptive wall speed"),
    ("stepwise_v0.05_s0.002", {"dt_safety": 0.8, "wall_velocity": 0.05, "params.loading.mode": "stepwise",
                               "params.loading.step": 0.002, "params.loading.unbalanced": 0.01},
     "loading: steps held to equilibrium"),
    # Cundall's local damping other than the paper's alpha = 0.08 (numerics.damping, paper eq. 7),
    # which the paper calls insignificant in quasi-static calculations: its drag on the moving
    # body at each wall speed (bench/accuracy/damping.py; docs/performance.md, "Local damping and
    # the wall speed")
    ("a0_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0}, "local damping, wall velocity"),
    ("a0_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0}, "local damping, wall velocity"),
    ("a0_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0}, "local damping, wall velocity"),
    ("a0_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0}, "local damping, wall velocity"),
    ("a0.02_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0.02}, "local damping, wall velocity"),
    ("a0.02_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0.02}, "local damping, wall velocity"),
    ("a0.02_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0.02}, "local damping, wall velocity"),
    ("a0.02_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0.02}, "local damping, wall velocity"),
    ("a0.04_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0.04}, "local damping, wall velocity"),
    ("a0.04_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0.04}, "local damping, wall velocity"),
    ("a0.04_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0.04}, "local damping, wall velocity"),
    ("a0.04_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0.04}, "local damping, wall velocity"),
    ("a0_v0.003125", {"dt_safety": 0.8, "wall_velocity": 0.003125, "numerics.damping": 0}, "local damping, slow wall (the limit)"),
    # a normal dashpot (numerics.contact_damping zeta) in place of the local damping: it damps
    # the grains' relative motion at their contacts, not the body's motion with the wall
    # (docs/performance.md, "Contact damping")
    ("a0_z0.1_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0, "numerics.contact_damping": 0.1}, "contact damping, no local damping"),
    ("a0_z0.1_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0, "numerics.contact_damping": 0.1}, "contact damping, no local damping"),
    ("a0_z0.1_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0, "numerics.contact_damping": 0.1}, "contact damping, no local damping"),
    ("a0_z0.3_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, no local damping"),
    ("a0_z0.3_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, no local damping"),
    ("a0_z0.3_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, no local damping"),
    ("a0_z0.3_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, fast wall"),
    ("a0_z0.3_v0.2", {"dt_safety": 0.8, "wall_velocity": 0.2, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, fast wall"),
    ("a0_z0.6_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0, "numerics.contact_damping": 0.6}, "stronger contact damping, fast wall"),
    ("a0_z0.6_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0, "numerics.contact_damping": 0.6}, "stronger contact damping"),
    ("a0_z0.3_v0.00625", {"dt_safety": 0.8, "wall_velocity": 0.00625, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, slower than the accurate preset"),
    ("a0_z0.3_v0.003125", {"dt_safety": 0.8, "wall_velocity": 0.003125, "numerics.damping": 0, "numerics.contact_damping": 0.3}, "contact damping, slow wall (its limit)"),
    ("a0.3_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0.3}, "local damping, wall velocity"),
    ("a0.3_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0.3}, "local damping, wall velocity"),
    ("a0.3_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0.3}, "local damping, wall velocity"),
    ("a0.3_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0.3}, "local damping, wall velocity"),
    ("a0.3_v0.003125", {"dt_safety": 0.8, "wall_velocity": 0.003125, "numerics.damping": 0.3}, "local damping, slow wall (the limit)"),
    ("a0.5_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0.5}, "local damping, wall velocity"),
    ("a0.5_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0.5}, "local damping, wall velocity"),
    ("a0.5_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0.5}, "local damping, wall velocity"),
    ("a0.5_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0.5}, "local damping, wall velocity"),
    ("a0.7_v0.1", {"dt_safety": 0.8, "wall_velocity": 0.1, "numerics.damping": 0.7}, "local damping, wall velocity"),
    ("a0.7_v0.05", {"dt_safety": 0.8, "wall_velocity": 0.05, "numerics.damping": 0.7}, "local damping, wall velocity"),
    ("a0.7_v0.025", {"dt_safety": 0.8, "wall_velocity": 0.025, "numerics.damping": 0.7}, "local damping, wall velocity"),
    ("a0.7_v0.0125", {"dt_safety": 0.8, "wall_velocity": 0.0125, "numerics.damping": 0.7}, "local damping, wall velocity"),
]
SCENE_E_C = 0.3e9  # [Pa] the scene's contact modulus (api/job_schema.cc), for the cost estimate
REFERENCE = SETTINGS[0][0]
DEFAULT_DT, DEFAULT_V = 0.5, 0.05
QUICK_SETTINGS = ["reference", "dt0.5", "fast"]

# The scene: the seed job (d50 = 5 mm, 2600 grains, 0.4 m x 0.2 m); --quick: a smaller body.
SCENE = {"d50": 0.005}
# --d50 2 or 1: the paper's finer scenes (the counts of params.preset d50_2mm / d50_1mm)
FINER_SCENES = {2: {"d50": 0.002, "count": 15600}, 1: {"d50": 0.001, "count": 62600}}
QUICK_SCENE = {"d50": 0.005, "count": 700, "length": 0.2, "height": 0.1}

# The metrics: (column, label, error kind) with kind "rel" (%) or "abs".
METRICS = [
    ("K_max", "K_max (averaged)", "rel"),
    ("K_max_raw", "K_max (raw sample)", "rel"),
    ("u_at_K_max", "u/h at K_max", "abs"),
    ("K_residual", "residual K", "rel"),
    ("incl_curved_deg", "curved zone inclination [deg]", "abs"),
    ("chord_curved_deg", "curved zone chord inclination [deg]", "abs"),
    ("thick_curved_d50", "curved zone thickness [d50]", "rel"),
    ("contacts_end", "final contacts", "rel"),
]
PLOT_METRICS = ["K_max", "u_at_K_max", "K_residual", "incl_curved_deg", "thick_curved_d50",
                "contacts_end"]  # one panel each (the chord inclination is in the CSV and table only)


def log(msg):
    sys.stderr.write(msg + "\n")
    sys.stderr.flush()


def fnum(v, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return "%.*g" % (digits, v)


# --------------------------------------------------------------------------------------------
# jobs

def scene_params(args):
    p = dict(QUICK_SCENE if args.quick else FINER_SCENES.get(args.d50_mm, SCENE))
    return p


def settle_job(args, seed):
    p = scene_params(args)
    p.update({"seed": seed, "u_over_h_end": 1e-4, "wall_velocity": DEFAULT_V})
    return {"scene": "earth_pressure", "params": p,
            "numerics": {"threads": 1, "dt_safety": DEFAULT_DT},
            "output": {"frames_at": [], "frame_every": 0}}


def model_mean_radius(packing_r, p):
    """The engine's r_mean (core/model.cc): over all grains, i.e. the free grains plus the rough
    bottom row (diameter bottom_grain_diameter x d50, default 0.5) and the wall column (d50)."""
    d50, length, height = p["d50"], p.get("length", 0.4), p.get("height", 0.2)
    db = 0.5 * d50
    nb = int(math.floor(length / db))
    rb = 0.5 * d50
    y0 = db + 0.1 * d50 + rb
    nw = int(math.floor((height - y0 + rb) / d50)) + 1
    return (sum(packing_r) + nb * 0.5 * db + nw * rb) / (len(packing_r) + nb + nw)


def push_job(args, seed, setting, packing_csv, r_mean):
    ov = dict(setting_overrides(setting))
    p = scene_params(args)
    p.update({"seed": seed, "packing": os.path.abspath(packing_csv), "u_over_h_end": args.u_end,
              "settle_gravity_factor": 1.0, "trim_to_height": False,
              "settle_max_time": args.resettle_time,
              "wall_velocity": ov.pop("wall_velocity", DEFAULT_V)})
    n = {"threads": 1, "dt_safety": ov.pop("dt_safety", DEFAULT_DT)}
    if "mass_scaling" in ov:
        n["mass_scaling"] = ov.pop("mass_scaling")
    if "skin_rmean" in ov:
        n["skin"] = ov.pop("skin_rmean") * r_mean
    for k, v in ov.items():  # literal JSON paths, e.g. params.material.E_c
        sec, _, key = k.partition(".")
        if sec not in ("numerics", "params") or not key:
            raise SystemExit("sweep.py: setting %s: unknown override %r" % (setting, k))
        node = {"numerics": n, "params": p}[sec]
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = v
    out = {"frames_at": [args.u_end], "frame_every": 0, "series_every": 1e-4}
    return {"scene": "earth_pressure", "params": p, "numerics": n, "output": out}


def setting_overrides(name):
    for s, ov, _ in SETTINGS:
        if s == name:
            return ov
    raise KeyError(name)


def setting_note(name):
    for s, _, note in SETTINGS:
        if s == name:
            return note
    return ""


def overrides_text(name):
    return " ".join("%s=%s" % (k, v) for k, v in setting_overrides(name).items())


def cost_estimate(name):
    """Relative push cost ~ steps ~ sqrt(E_c) / (dt_safety sqrt(mass_scaling) v), for ordering."""
    ov = setting_overrides(name)
    return math.sqrt(ov.get("params.material.E_c", SCENE_E_C) / SCENE_E_C) / (
        ov.get("dt_safety", DEFAULT_DT) * math.sqrt(ov.get("mass_scaling", 1.0)) * ov.get("wall_velocity", DEFAULT_V))


def sha1_of(path):
    with open(path, "rb") as f:
        return hashlib.sha1(f.read()).hexdigest()


def run_dem(dem, job, run_dir, args, extra=""):
    """Runs one job in run_dir unless already done with the same job (and the same packing,
    given in extra). Returns a status string."""
    req = os.path.join(run_dir, "request.json")
    stamp_path = os.path.join(run_dir, "stamp.txt")
    text = json.dumps(job, indent=1, sort_keys=True)
    stamp = text + "\n" + extra
    old = None
    if os.path.exists(stamp_path):
        with open(stamp_path) as f:
            old = f.read()
    if not args.rerun and old == stamp:
        if os.path.exists(os.path.join(run_dir, "summary.json")):
            return "done"
        if os.path.exists(os.path.join(run_dir, "error.txt")) and not args.retry_failed:
            return "failed before (kept; --retry-failed runs it again)"
    elif old is not None and old != stamp:
        log("  %s: the job or its packing changed, running again" % run_dir)
    if os.path.isdir(run_dir):
        shutil.rmtree(run_dir)
    os.makedirs(run_dir)
    with open(req, "w") as f:
        f.write(text)
    with open(stamp_path, "w") as f:
        f.write(stamp)
    t0 = time.monotonic()
    r = subprocess.run([dem, "run", req, "--out", run_dir, "--threads", "1", "--quiet"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wall = time.monotonic() - t0
    with open(os.path.join(run_dir, "process.json"), "w") as f:
        json.dump({"job_wall_s": wall, "returncode": r.returncode,
                   "finished": datetime.datetime.now().isoformat(timespec="seconds")}, f)
    if r.returncode != 0 or not os.path.exists(os.path.join(run_dir, "summary.json")):
        with open(os.path.join(run_dir, "error.txt"), "w") as f:
            f.write(r.stderr[-4000:] + r.stdout[-2000:])
        return "FAILED: " + (r.stderr.strip().splitlines() or ["?"])[-1]
    return "ran in %.1f s" % wall


def read_frame0(h5path):
    with h5py.File(h5path, "r") as f:
        fr = f["frames"]["000000"]
        g = fr["grains"]
        return g["x"][()], g["y"][()], g["r"][()]


def write_packing(settle_dir, csv_path):
    x, y, r = read_frame0(os.path.join(settle_dir, "result.h5"))
    tmp = csv_path + ".tmp"
    with open(tmp, "w") as f:
        f.write("# settled packing: frame 0 of %s (free grains)\nx,y,z,r\n" % settle_dir)
        for a, b, c in zip(x, y, r):
            f.write("%r,%r,0,%r\n" % (float(a), float(b), float(c)))
    os.replace(tmp, csv_path)
    return r


def read_packing_csv(path):
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=2)
    return data[:, 0], data[:, 1], data[:, 3]


# --------------------------------------------------------------------------------------------
# metrics

def load_json(path):
    with open(path) as f:
        return json.load(f)


def series_of(run_dir):
    s = load_json(os.path.join(run_dir, "series.json"))
    cols = s["columns"]
    rows = np.asarray(s["rows"], dtype=float)
    return {c: rows[:, k] for k, c in enumerate(cols)} if rows.size else {c: np.zeros(0) for c in cols}


def averaged_peak(u, K, w):
    """(max of Kavg, u at it) with Kavg(u_i) = mean of K_j over |u_j - u_i| <= w/2, at the
    samples whose whole window lies inside the series."""
    if len(u) < 2:
        return float("nan"), float("nan")
    cs = np.concatenate([[0.0], np.cumsum(K)])
    lo = np.searchsorted(u, u - 0.5 * w - 1e-12, side="left")
    hi = np.searchsorted(u, u + 0.5 * w + 1e-12, side="right")
    avg = (cs[hi] - cs[lo]) / np.maximum(1, hi - lo)
    ok = (u >= u[0] + 0.5 * w - 1e-12) & (u <= u[-1] - 0.5 * w + 1e-12)
    if not ok.any():
        return float("nan"), float("nan")
    i = int(np.argmax(np.where(ok, avg, -np.inf)))
    return float(avg[i]), float(u[i])


def run_metrics(run_dir, args, packing=None):
    s = load_json(os.path.join(run_dir, "summary.json"))
    ser = series_of(run_dir)
    u, K = ser["u_over_h"], ser["K"]
    proc = {}
    if os.path.exists(os.path.join(run_dir, "process.json")):
        proc = load_json(os.path.join(run_dir, "process.json"))
    settle = s.get("settle", {})
    wt = ser.get("wall_time", np.zeros(0))
    push_start = float(wt[0]) if len(wt) else float("nan")
    m = {
        "job_wall_s": proc.get("job_wall_s", float("nan")),
        "runner_wall_s": s.get("wall_s"),
        "settle_wall_s": push_start,
        "push_wall_s": s.get("wall_s", float("nan")) - push_start,
        "steps": s.get("steps"),
        "push_steps": s.get("steps", 0) - settle.get("steps", 0),
        "settle_steps": settle.get("steps"),
        "settle_time_s": settle.get("time_s"),
        "dt_s": s.get("dt_s"),
        "particles": s.get("particles"),
        "particle_steps_per_s": s.get("particle_steps_per_s"),
        "inertial_number": s.get("inertial_number"),
        "e0": s.get("e0"),
        "K_max_raw": s.get("K_max"),
        "u_at_K_max_raw": s.get("u_over_h_at_K_max"),
        "contacts_start": s.get("contacts_start"),
        "contacts_end": s.get("contacts_end"),
        "K_residual_runner": s.get("K_residual"),
    }
    m["K_max"], m["u_at_K_max"] = averaged_peak(u, K, args.k_window)
    r0, r1 = args.residual
    sel = (u >= r0 - 1e-9) & (u <= r1 + 1e-9)
    m["K_residual"] = float(K[sel].mean()) if sel.any() else float("nan")
    sh = s.get("shear_final", {})
    cur = sh.get("curved", {})
    found = bool(cur.get("found", False))
    m["curved_found"] = int(found)
    m["incl_curved_deg"] = cur.get("inclination_deg", float("nan")) if found else float("nan")
    m["chord_curved_deg"] = cur.get("chord_inclination_deg", float("nan")) if found else float("nan")
    m["thick_curved_d50"] = cur.get("thickness_d50", float("nan")) if found else float("nan")
    rad = sh.get("radial", {})
    m["radial_found"] = int(bool(rad.get("found", False)))
    m["incl_radial_deg"] = rad.get("inclination_to_vertical_deg", float("nan")) if rad.get("found") else float("nan")
    if packing is not None and h5py is not None and os.path.exists(os.path.join(run_dir, "result.h5")):
        px, py, pr = packing
        x, y, r = read_frame0(os.path.join(run_dir, "result.h5"))
        if len(x) == len(px) and np.array_equal(r, pr):
            m["frame0_max_disp_d50"] = float(np.max(np.hypot(x - px, y - py)) / scene_params(args)["d50"])
        else:
            m["frame0_max_disp_d50"] = float("nan")
            log("  %s: frame 0 has %d grains, the packing %d (or other radii)" % (run_dir, len(x), len(px)))
    return m


def error(x, ref, kind):
    if x is None or ref is None or not (math.isfinite(x) and math.isfinite(ref)):
        return float("nan")
    if kind == "abs":
        return x - ref
    return 100.0 * (x - ref) / abs(ref) if ref != 0 else float("nan")


# --------------------------------------------------------------------------------------------
# outputs

def pareto(points):
    """Indices of the points (t, e) that no other point beats in both (<=, with one <)."""
    idx = []
    for i, (t, e) in enumerate(points):
        if not (math.isfinite(t) and math.isfinite(e)):
            continue
        dominated = any(math.isfinite(t2) and math.isfinite(e2) and t2 <= t and e2 <= e and (t2 < t or e2 < e)
                        for j, (t2, e2) in enumerate(points) if j != i)
        if not dominated:
            idx.append(i)
    return sorted(idx, key=lambda i: points[i][0])


def nanmed(v):
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else float("nan")


def nanmax(v):
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(max(v)) if v else float("nan")


def write_csv(path, rows, cols):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([fnum(r.get(c), 6) if isinstance(r.get(c), (float, int, np.floating, np.integer))
                        and not isinstance(r.get(c), bool) else r.get(c, "") for c in cols])


def report(args, seeds, settings, settle_rows, runs):
    out = args.out
    # errors against the reference of the same seed
    ref = {r["seed"]: r for r in runs if r["setting"] == REFERENCE and r["status"] == "ok"}
    for r in runs:
        rr = ref.get(r["seed"])
        for key, _, kind in METRICS:
            r["err_" + key] = error(r.get(key), rr.get(key), kind) if (rr and r["status"] == "ok") else float("nan")
        r["err_incl_rel_pct"] = (error(r.get("incl_curved_deg"), rr.get("incl_curved_deg"), "rel")
                                 if (rr and r["status"] == "ok") else float("nan"))
        r["err_K_incl_max_pct"] = nanmax([abs(r["err_K_max"]), abs(r["err_incl_rel_pct"])]) \
            if math.isfinite(r["err_K_max"]) or math.isfinite(r["err_incl_rel_pct"]) else float("nan")
    run_cols = (["seed", "setting", "note", "overrides", "status", "dt_safety", "wall_velocity",
                 "mass_scaling", "skin_m", "push_wall_s", "settle_wall_s", "runner_wall_s",
                 "job_wall_s", "push_steps", "settle_steps", "steps", "dt_s", "particles",
                 "particle_steps_per_s", "inertial_number", "frame0_max_disp_d50", "e0"]
                + [k for k, _, _ in METRICS] + ["K_max_raw", "u_at_K_max_raw", "K_residual_runner",
                                                "contacts_start", "curved_found", "incl_radial_deg"]
                + ["err_" + k for k, _, _ in METRICS] + ["err_incl_rel_pct", "err_K_incl_max_pct"])
    seen = []
    for c in run_cols:  # keep order, drop duplicates
        if c not in seen:
            seen.append(c)
    write_csv(os.path.join(out, "runs.csv"), runs, seen)
    write_csv(os.path.join(out, "settle.csv"), settle_rows,
              ["seed", "status", "settle_wall_s", "job_wall_s", "settle_time_s", "settle_steps",
               "grains", "grains_removed_above_h", "e0", "reached_equilibrium"])

    # per setting
    refs = [ref[s] for s in seeds if s in ref]
    scatter = {"setting": "scatter_between_seeds", "note": "std (range) of the reference over %d seeds" % len(refs),
               "n_seeds": len(refs)}
    for key, _, kind in METRICS:
        v = [r[key] for r in refs if r.get(key) is not None and math.isfinite(r[key])]
        if len(v) >= 2:
            mean = float(np.mean(v))
            std, rng = float(np.std(v, ddof=1)), float(max(v) - min(v))
            if kind == "rel" and mean != 0:
                std, rng = 100 * std / abs(mean), 100 * rng / abs(mean)
            scatter["std_" + key], scatter["range_" + key] = std, rng
        else:
            scatter["std_" + key] = scatter["range_" + key] = float("nan")
    v = [r["incl_curved_deg"] for r in refs if math.isfinite(r.get("incl_curved_deg", float("nan")))]
    scatter["std_incl_rel_pct"] = (100 * float(np.std(v, ddof=1)) / abs(float(np.mean(v)))
                                   if len(v) >= 2 else float("nan"))
    summ = []
    for name in settings:
        rs = [r for r in runs if r["setting"] == name]
        ok = [r for r in rs if r["status"] == "ok"]
        row = {"setting": name, "note": setting_note(name), "overrides": overrides_text(name),
               "n_seeds": len(ok), "n_failed": len(rs) - len(ok),
               "median_push_wall_s": nanmed([r["push_wall_s"] for r in ok]),
               "median_job_wall_s": nanmed([r["job_wall_s"] for r in ok]),
               "median_push_steps": nanmed([r["push_steps"] for r in ok]),
               "median_settle_wall_s": nanmed([r["settle_wall_s"] for r in ok]),
               "n_curved_found": sum(int(r.get("curved_found", 0)) for r in ok)}
        for key, _, _ in METRICS + [("incl_rel_pct", "", ""), ("K_incl_max_pct", "", "")]:
            e = [abs(r["err_" + key]) for r in ok]
            row["med_abs_err_" + key] = nanmed(e)
            row["max_abs_err_" + key] = nanmax(e)
        summ.append(row)
    pts = [(r["median_push_wall_s"], r["max_abs_err_K_incl_max_pct"]) for r in summ]
    front = set(pareto(pts))
    for i, r in enumerate(summ):
        r["pareto"] = int(i in front)
    summ_cols = ["setting", "note", "overrides", "n_seeds", "n_failed", "n_curved_found", "pareto",
                 "median_push_wall_s",
                 "median_job_wall_s", "median_push_steps", "median_settle_wall_s"]
    for key in [k for k, _, _ in METRICS] + ["incl_rel_pct", "K_incl_max_pct"]:
        summ_cols += ["med_abs_err_" + key, "max_abs_err_" + key]
    for key in [k for k, _, _ in METRICS] + ["incl_rel_pct"]:
        summ_cols += ["std_" + key, "range_" + key]
    write_csv(os.path.join(out, "summary.csv"), summ + [scatter], summ_cols)
    plot(args, summ, scatter, runs)
    table(args, seeds, summ, scatter, settle_rows, runs)
    return summ, scatter


def plot(args, summ, scatter, runs):
    labels = {k: l for k, l, _ in METRICS}
    kinds = {k: kd for k, _, kd in METRICS}
    fig, axes = plt.subplots(2, 4, figsize=(18, 8.5))
    axes = axes.ravel()

    def panel(ax, ykey_med, ykey_max, title, ylabel, band=None, line=None):
        t = np.array([r["median_push_wall_s"] for r in summ], dtype=float)
        med = np.array([r[ykey_med] for r in summ], dtype=float) if ykey_med else None
        mx = np.array([r[ykey_max] for r in summ], dtype=float)
        y = mx if med is None else med
        if not np.isfinite(t).any() or not np.isfinite(mx).any():
            ax.text(0.5, 0.5, "no data\n(not found or one seed only)", ha="center", va="center",
                    transform=ax.transAxes, color="gray")
            ax.set_title(title, fontsize=10)
            ax.set_xlabel("push wall time [s]")
            return
        front = pareto(list(zip(t, mx)))
        if med is not None:
            ax.errorbar(t, med, yerr=[np.zeros_like(med), np.maximum(mx - med, 0)],
                        fmt="o", color="tab:blue", ms=5, capsize=2, label="median (bar: max) over seeds")
        else:
            ax.plot(t, mx, "o", color="tab:blue", ms=5, label="max over seeds")
        if front:
            ax.plot(t[front], mx[front], "-", color="tab:red", lw=1.5, zorder=0,
                    label="Pareto front (max over seeds)")
            ax.plot(t[front], mx[front], "o", mfc="none", mec="tab:red", ms=10)
        for i, r in enumerate(summ):
            if math.isfinite(t[i]) and math.isfinite(y[i]):
                ax.annotate(r["setting"], (t[i], y[i]), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        if band is not None and math.isfinite(band):
            ax.axhspan(0, band, color="tab:green", alpha=0.15, label="between-seed std (reference)")
        if line is not None:
            ax.axhline(line, color="k", ls="--", lw=0.8, label="%g" % line)
        ax.set_xscale("log")
        ax.set_xlabel("push wall time [s] (median over seeds, 1 thread)")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.set_ylim(bottom=0)
        ax.grid(True, which="both", alpha=0.3)

    panel(axes[0], None, "max_abs_err_K_incl_max_pct",
          "max(|dK_max|, |d inclination|) vs reference", "error [%] (max over seeds)",
          band=scatter.get("std_K_max"), line=3.0)
    axes[0].legend(fontsize=7, loc="upper right")
    for ax, key in zip(axes[1:], PLOT_METRICS):
        unit = "[%]" if kinds[key] == "rel" else ("[u/h]" if key == "u_at_K_max" else "[deg]")
        panel(ax, "med_abs_err_" + key, "max_abs_err_" + key, "|error| of " + labels[key],
              "|error| " + unit, band=scatter.get("std_" + key))
    axes[1].legend(fontsize=7, loc="upper right")
    # last panel: K against u/h of every run of the first seed
    ax = axes[7]
    seed0 = min(r["seed"] for r in runs) if runs else None
    for r in runs:
        if r["seed"] != seed0 or r["status"] != "ok":
            continue
        ser = series_of(r["dir"])
        ax.plot(ser["u_over_h"], ser["K"], lw=0.6 if r["setting"] != REFERENCE else 1.2,
                color="k" if r["setting"] == REFERENCE else None, label=r["setting"])
    ax.set_xlabel("u/h")
    ax.set_ylabel("K")
    ax.set_title("K against u/h, seed %s" % seed0, fontsize=10)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, alpha=0.3)
    fig.suptitle("demd earth-pressure scene: run time against error (%s; u/h end %g; seeds %s)"
                 % ("QUICK test scene" if args.quick else ("d50 = 5 mm seed scene" if args.d50_mm == 5 else "d50 = %d mm scene" % args.d50_mm), args.u_end,
                    ",".join(str(s) for s in sorted({r["seed"] for r in runs}))))
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "pareto.png"), dpi=110)
    plt.close(fig)


def table(args, seeds, summ, scatter, settle_rows, runs):
    def fe(v):
        a = abs(v)
        return "%.0f" % v if a >= 100 else "%.1f" % v if a >= 1 else "%.2g" % v

    def mm(r, key, digits=2):
        a, b = r["med_abs_err_" + key], r["max_abs_err_" + key]
        if not math.isfinite(a):
            return "-"
        if r["n_seeds"] <= 1:
            return fe(a)
        return "%s (%s)" % (fe(a), fe(b))

    lines = []
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if ln.startswith("model name"):
                    cpu = ln.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    argv, skip = [], False
    for a in sys.argv[1:]:  # the command line as given, less the binary's path
        if skip:
            skip = False
        elif a == "--dem":
            skip = True
        elif not a.startswith("--dem="):
            argv.append(a)
    cmd = " ".join(["/usr/bin/python3 bench/accuracy/sweep.py"] + argv)
    lines.append("<!-- BEGIN accuracy -->")
    lines.append("Measured on %s (%d cores), %d run(s) at a time with 1 engine thread each, by `%s`%s:"
                 % (cpu or platform.machine(), os.cpu_count() or 0,
                    args.jobs, cmd, " (QUICK test scene, not the seed scene)" if args.quick else ""))
    lines.append("")
    lines.append("Every setting pushes the same settled packing of each seed to u/h = %g; errors against "
                 "the reference setting of the same seed, median over %d seed(s) (max in brackets); "
                 "relative in %%, u/h at the peak in u/h, inclination in degrees." % (args.u_end, len(seeds)))
    lines.append("")
    lines.append("| setting | overrides | push wall [s] | push steps | K_max [%] | u/h at K_max "
                 "| residual K [%] | curved incl. [deg] | chord incl. [deg] | curved thick. [%] "
                 "| contacts [%] | zone found | Pareto |")
    lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in summ:
        steps = r["median_push_steps"]
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %d/%d | %s |" % (
            r["setting"] + (" (%d failed)" % r["n_failed"] if r["n_failed"] else ""),
            r["overrides"].replace("wall_velocity", "v").replace("dt_safety", "dt"),
            fnum(r["median_push_wall_s"], 3), "{:,}".format(int(steps)) if math.isfinite(steps) else "-",
            mm(r, "K_max"), mm(r, "u_at_K_max", 2), mm(r, "K_residual"), mm(r, "incl_curved_deg"),
            mm(r, "chord_curved_deg"), mm(r, "thick_curved_d50"), mm(r, "contacts_end"),
            r["n_curved_found"], r["n_seeds"], "yes" if r["pareto"] else ""))

    def sc(key):
        a, b = scatter.get("std_" + key, float("nan")), scatter.get("range_" + key, float("nan"))
        return "-" if not math.isfinite(a) else "%s (%s)" % (fe(a), fe(b))

    lines.append("| *between seeds* | reference, std (range) over %d seeds | | | %s | %s | %s | %s | %s | %s | %s | | |"
                 % (scatter["n_seeds"], sc("K_max"), sc("u_at_K_max"), sc("K_residual"),
                    sc("incl_curved_deg"), sc("chord_curved_deg"), sc("thick_curved_d50"),
                    sc("contacts_end")))
    lines.append("")
    ref = {r["seed"]: r for r in runs if r["setting"] == REFERENCE and r["status"] == "ok"}
    if ref:
        lines.append("Reference values per seed: " + "; ".join(
            "seed %s: K_max %s at u/h %s, residual K %s, %s, %s contacts"
            % (s, fnum(r["K_max"], 3), fnum(r["u_at_K_max"], 3), fnum(r["K_residual"], 3),
               ("curved zone %s deg (chord %s deg), %s d50 thick" % (
                   fnum(r["incl_curved_deg"], 3), fnum(r["chord_curved_deg"], 3), fnum(r["thick_curved_d50"], 3)))
               if r.get("curved_found") else "no curved zone found", fnum(r["contacts_end"], 4))
            for s, r in sorted(ref.items())) + ".")
        lines.append("")
    if settle_rows:
        lines.append("Settling (once per seed, generation to the trimmed packing at 1 g, not in the push "
                     "times): " + "; ".join("seed %s %s s wall (%s s simulated, %s grains)"
                                          % (r["seed"], fnum(r.get("settle_wall_s"), 3),
                                             fnum(r.get("settle_time_s"), 3), r.get("grains", "?"))
                                          for r in settle_rows) + ".")
        d = [r.get("frame0_max_disp_d50") for r in runs if r["status"] == "ok"]
        d = [x for x in d if x is not None and math.isfinite(x)]
        if d:
            lines.append("The re-settling of the given packing before each push (settle_max_time %g s) "
                         "moved no grain more than %s d50." % (args.resettle_time, fnum(max(d), 2)))
        lines.append("")
    lines.append("K_max: the largest K averaged over a u/h window of %g; residual K: mean K over "
                 "u/h %g-%g; the curved zone from the last frame (u/h = %g). Definitions in the "
                 "header of `bench/accuracy/sweep.py`; per-run values in `runs.csv`, the plot `pareto.png`."
                 % (args.k_window, args.residual[0], args.residual[1], args.u_end))
    lines.append("<!-- END accuracy -->")
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


# --------------------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dem", default=os.path.join(REPO, "build/server/dem"), help="dem CLI binary")
    ap.add_argument("--out", default=None, help="output folder (default bench/accuracy/out, "
                    "--quick: bench/accuracy/out/quick)")
    ap.add_argument("--seeds", default=None, help="comma-separated seeds (default 1,2,3; --quick: 1)")
    ap.add_argument("--settings", default=None, help="comma-separated setting names, or all (default all; "
                    "--quick: %s); the reference is always added" % ",".join(QUICK_SETTINGS))
    ap.add_argument("--d50", dest="d50_mm", type=int, choices=[5, 2, 1], default=5,
                    help="the scene's d50 in mm (default 5; 2 and 1: the paper's 15,600 and 62,600 "
                    "grains, outputs in out/d50_<d>mm)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time (default 2)")
    ap.add_argument("--quick", action="store_true",
                    help="test mode: 1 seed, 3 settings, 700 grains in 0.2 m x 0.1 m, u/h end 0.02")
    ap.add_argument("--u-end", type=float, default=None, help="u/h at the end of the push (0.15; quick 0.02)")
    ap.add_argument("--residual", default=None, help="u/h window of the residual K (0.10,0.15; quick 0.015,0.02)")
    ap.add_argument("--k-window", type=float, default=0.005, help="u/h width of the K average (0.005)")
    ap.add_argument("--resettle-time", type=float, default=1e-6,
                    help="params.settle_max_time of the push jobs [s] (default 1e-6: one chunk)")
    ap.add_argument("--retry-failed", action="store_true", help="run failed runs again")
    ap.add_argument("--rerun", action="store_true",
                    help="run everything again (e.g. after an engine change), also what is done")
    ap.add_argument("--report-only", action="store_true", help="run nothing, rebuild the outputs")
    ap.add_argument("--list", action="store_true", help="print the settings table and exit")
    args = ap.parse_args()

    if args.list:
        for name, ov, note in SETTINGS:
            print("%-18s %-55s %s" % (name, json.dumps(ov), note))
        return 0
    if args.quick and args.d50_mm != 5:
        ap.error("--quick runs the small d50 = 5 mm body only")
    args.out = os.path.abspath(args.out or os.path.join(
        HERE, "out", "quick" if args.quick else ("" if args.d50_mm == 5 else "d50_%dmm" % args.d50_mm)))
    seeds = [int(s) for s in (args.seeds or ("1" if args.quick else "1,2,3")).split(",") if s]
    if args.settings == "all":
        args.settings = ",".join(n for n, _, _ in SETTINGS)
    names = [s for s in (args.settings.split(",") if args.settings else
                         (QUICK_SETTINGS if args.quick else [n for n, _, _ in SETTINGS])) if s]
    known = [n for n, _, _ in SETTINGS]
    for n in names:
        if n not in known:
            ap.error("unknown setting %r; known: %s" % (n, ", ".join(known)))
    if REFERENCE not in names:
        names.insert(0, REFERENCE)
    names = [n for n in known if n in names]  # table order
    if args.u_end is None:
        args.u_end = 0.02 if args.quick else 0.15
    if args.residual is None:
        args.residual = (0.015, 0.02) if args.quick else (0.10, 0.15)
    else:
        args.residual = tuple(float(v) for v in args.residual.split(","))
    if h5py is None:
        ap.error("h5py is missing: run with /usr/bin/python3 (Debian python3-h5py)")
    args.dem = os.path.abspath(args.dem)
    if not args.report_only and not os.access(args.dem, os.X_OK):
        ap.error("no dem binary at %s (build it: cmake --build build --target dem, or give --dem)" % args.dem)
    os.makedirs(os.path.join(args.out, "packings"), exist_ok=True)
    log("sweep: %d seed(s) %s, %d setting(s) %s, u/h end %g, %d at a time, out %s"
        % (len(seeds), seeds, len(names), ",".join(names), args.u_end, args.jobs, args.out))
    t_start = time.monotonic()

    # 1. settle once per seed
    settle_rows, packings = [], {}

    def do_settle(seed):
        d = os.path.join(args.out, "runs", "seed%d" % seed, "_settle")
        st = "report-only" if args.report_only else run_dem(args.dem, settle_job(args, seed), d, args)
        return seed, d, st

    with cf.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        for seed, d, st in ex.map(do_settle, seeds):
            log("  settle seed %d: %s" % (seed, st))
            row = {"seed": seed, "status": "ok" if os.path.exists(os.path.join(d, "summary.json")) else st}
            if row["status"] == "ok":
                s = load_json(os.path.join(d, "summary.json"))
                ser = series_of(d)
                si = s.get("settle", {})
                row.update({"settle_wall_s": float(ser["wall_time"][0]) if len(ser["wall_time"]) else float("nan"),
                            "job_wall_s": load_json(os.path.join(d, "process.json")).get("job_wall_s")
                            if os.path.exists(os.path.join(d, "process.json")) else float("nan"),
                            "settle_time_s": si.get("time_s"), "settle_steps": si.get("steps"),
                            "grains": si.get("grains"), "grains_removed_above_h": si.get("grains_removed_above_h"),
                            "e0": si.get("e0_3d"), "reached_equilibrium": si.get("reached_equilibrium")})
                csv_path = os.path.join(args.out, "packings", "seed%d.csv" % seed)
                if not os.path.exists(csv_path) or os.path.getmtime(csv_path) < os.path.getmtime(
                        os.path.join(d, "result.h5")):
                    write_packing(d, csv_path)
                packings[seed] = csv_path
            settle_rows.append(row)

    # 2. push every setting from each seed's packing
    tasks = []
    for seed in seeds:
        if seed not in packings:
            continue
        pk = read_packing_csv(packings[seed])
        r_mean = model_mean_radius(pk[2], scene_params(args))
        for name in names:
            d = os.path.join(args.out, "runs", "seed%d" % seed, name)
            tasks.append((cost_estimate(name), seed, name, d, push_job(args, seed, name, packings[seed], r_mean), pk))
    tasks.sort(key=lambda t: -t[0])  # longest first: the last runs finish together

    def do_push(t):
        _, seed, name, d, job, pk = t
        st = "report-only" if args.report_only else run_dem(args.dem, job, d, args,
                                                            "packing sha1 " + sha1_of(job["params"]["packing"]))
        return t, st

    runs = []
    with cf.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        futures = [ex.submit(do_push, t) for t in tasks]
        for fut in cf.as_completed(futures):
            t, st = fut.result()
            _, seed, name, d, job, pk = t
            ok = os.path.exists(os.path.join(d, "summary.json"))
            row = {"seed": seed, "setting": name, "note": setting_note(name), "overrides": overrides_text(name),
                   "status": "ok" if ok else ("missing" if st == "report-only" else "failed"), "dir": d,
                   "dt_safety": job["numerics"]["dt_safety"], "wall_velocity": job["params"]["wall_velocity"],
                   "mass_scaling": job["numerics"].get("mass_scaling", 1.0),
                   "skin_m": job["numerics"].get("skin", 0.0)}
            if ok:
                row.update(run_metrics(d, args, packing=pk))
                log("  seed %d %-16s %s: push %.1f s, K_max %.3g, u/h %.3g, K_res %.3g, incl %s, contacts %s"
                    % (seed, name, st, row["push_wall_s"], row["K_max"], row["u_at_K_max"], row["K_residual"],
                       fnum(row["incl_curved_deg"], 3) or "-", fnum(row["contacts_end"])))
            else:
                log("  seed %d %-16s %s" % (seed, name, st))
            runs.append(row)
    order = {n: i for i, n in enumerate(names)}
    runs.sort(key=lambda r: (r["seed"], order[r["setting"]]))
    summ, scatter = report(args, seeds, names, settle_rows, runs)
    log("sweep: done in %.0f s; %s/{runs.csv,settle.csv,summary.csv,pareto.png,table.md}"
        % (time.monotonic() - t_start, args.out))
    with open(os.path.join(args.out, "table.md")) as f:
        sys.stdout.write(f.read())
    return 0 if all(r["status"] == "ok" for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
