#!/usr/bin/env python3
"""The seed job at the fast preset, from Python: submit, watch, plot.

Submits the paper's passive earth-pressure scene (the default earth_pressure job, d50 = 5 mm)
with ``numerics.preset = "fast"`` to a running demd (``scripts/run.sh`` starts one), follows its
event stream with a progress bar, then plots the earth-pressure coefficient K against the wall
displacement u/h from the series (a pandas DataFrame) and the grains' rotations at the last
frame (numpy arrays of the ``particles`` field, and the windowed ``rotation`` grid), and saves
two PNGs. Written as notebook cells: each ``# %%`` block runs on its own in Jupyter.

    /usr/bin/python3 python/examples/seed_fast.py --out docs/img
    /usr/bin/python3 python/examples/seed_fast.py --job ID --out figs   # plot an earlier job
"""
# %% setup
import argparse
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

try:
    import demd
except ImportError:  # not installed: the package beside this folder
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import demd

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--url", default=os.environ.get("DEMD_URL", "http://127.0.0.1:8080"))
ap.add_argument("--out", default=".", help="folder of the PNGs")
ap.add_argument("--job", help="plot this job instead of submitting one")
args = ap.parse_args()
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)
client = demd.Client(args.url)

# %% submit the seed job at the fast preset and watch it
if args.job:
    job_id = args.job
else:
    job = client.submit({"scene": "earth_pressure", "numerics": {"preset": "fast"}})
    job_id = job["id"]
    print(f"job {job_id}: {job['job']['params']['count']} grains, d50 {job['job']['params']['d50']} m, "
          f"wall {job['job']['params']['wall_velocity']} m/s", file=sys.stderr)
try:
    rec = client.wait(job_id, progress=True, check=True)
except demd.JobFailed as e:
    sys.exit(f"the job did not succeed: {e}")
s = rec["summary"]
params, numerics = rec["job"]["params"], rec["job"]["numerics"]
residual = "none (the push ended before u/h = 0.10)" if s.get("K_residual") is None else f"{s['K_residual']:.3f}"
print(f"K_max {s['K_max']:.3f} at u/h {s['u_over_h_at_K_max']:.4f}; residual K {residual}; "
      f"e0 {s['e0']:.3f}; {s['particles']} grains, {s['steps']} steps in {s['wall_s']:.1f} s")

# %% K against u/h, from the series as a pandas DataFrame
df = client.series(job_id)
# the samples come every 1e-4 in u/h (output.series_every); a running mean over 0.005 in u/h
# shows the trend under the force network's fluctuations
n = max(1, int(round(0.005 / np.median(np.diff(df["u_over_h"].to_numpy())))))
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(df["u_over_h"], df["K"], lw=0.6, color="C0", alpha=0.5, label="K (samples)")
ax.plot(df["u_over_h"], df["K"].rolling(n, center=True).mean(), lw=1.8, color="C0",
        label="running mean over u/h = 0.005")
ax.plot([s["u_over_h_at_K_max"]], [s["K_max"]], "o", color="C3", label=f"K_max = {s['K_max']:.2f}")
ax.set_xlabel("wall displacement u/h [-]")
ax.set_ylabel("earth pressure coefficient K [-]")
ax.set_title(f"{params['mode']} earth pressure, d50 = {params['d50'] * 1000:g} mm, preset {numerics['preset']} "
             f"(job {job_id})", fontsize=9)
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out / "seed_fast_K_vs_u_over_h.png", dpi=110)
print(f"wrote {out / 'seed_fast_K_vs_u_over_h.png'}")

# %% the rotation field of the last frame: each grain's rotation, and the windowed grid
grains = client.field(job_id, "particles")   # dict of numpy arrays, the latest frame
grid = client.field(job_id, "rotation")      # demd.Grid: values (ny, nx) [deg], x, y [m]
frame = next(f for f in client.frames(job_id) if f["frame"] == grains["frame"])
fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True)
d = 2 * grains["r"]
discs = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=np.column_stack([grains["x"], grains["y"]]),
                          offset_transform=a1.transData, cmap="coolwarm", clim=(-30, 30))
discs.set_array(grains["omega_deg"])
a1.add_collection(discs)
a1.set_xlim(grains["x"].min() - 0.01, grains["x"].max() + 0.01)
a1.set_ylim(grains["y"].min() - 0.01, grains["y"].max() + 0.01)
a1.set_aspect("equal")
a1.set_ylabel("y [m]")
a1.set_title(f"grain rotation at frame {grains['frame']} (u/h = {frame['u_over_h']:.3f}), positive clockwise", fontsize=9)
fig.colorbar(discs, ax=a1, label="rotation [deg]", shrink=0.8)
dx, dy = grid.x[1] - grid.x[0] if len(grid.x) > 1 else 0, grid.y[1] - grid.y[0] if len(grid.y) > 1 else 0
im = a2.imshow(grid.values, origin="lower", cmap="coolwarm", vmin=-30, vmax=30,
               extent=(grid.x[0] - dx / 2, grid.x[-1] + dx / 2, grid.y[0] - dy / 2, grid.y[-1] + dy / 2))
a2.set_aspect("equal")
a2.set_xlabel("x [m] (wall at the left)")
a2.set_ylabel("y [m]")
a2.set_title(f"rotation averaged over windows of {grid.window * 1000:.0f} mm", fontsize=9)
fig.colorbar(im, ax=a2, label="rotation [deg]", shrink=0.8)
fig.tight_layout()
fig.savefig(out / "seed_fast_rotation_last_frame.png", dpi=90)
print(f"wrote {out / 'seed_fast_rotation_last_frame.png'}")
