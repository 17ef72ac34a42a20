#!/usr/bin/python3
"""shear_overlay.py: draw the shear-zone estimates over omega^c for checking by eye.

Usage: mkdir -p /tmp/shear && build/bench/dem_shear_real_frames out/validation /tmp/shear
       /usr/bin/python3 scripts/shear_overlay.py /tmp/shear/*.json   (writes <name>.png beside each)
Needs numpy and matplotlib.
"""
import json, math, os, sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

for path in sys.argv[1:]:
    z = json.load(open(path))
    r = json.load(open(os.path.join(z["frame_dir"], "rotation.json")))
    nx, ny = r["nx"], r["ny"]
    v = np.array(r["values"], float).reshape(ny, nx)
    c = np.array(r["counts"]).reshape(ny, nx)
    v[c == 0] = np.nan
    ox, oy = r["origin"]
    sx, sy = r["spacing"]
    ext = [ox - sx / 2, ox + (nx - 0.5) * sx, oy - sy / 2, oy + (ny - 0.5) * sy]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    im = ax.imshow(v, origin="lower", extent=ext, cmap="RdBu_r", vmin=-20, vmax=20)
    fig.colorbar(im, ax=ax, label="omega^c [deg]")
    ax.plot(z["x"], z["y"], "k-", lw=2, label="curved: %.1f deg, t %.1f mm%s" % (
        z["incl"], 1000 * z["t"], "" if z["found"] else " (not significant)"))
    ax.plot(z["ridge_x"], z["ridge_y"], "k.", ms=3, label="ridge")
    psi = math.radians(z["psi"])
    L = z["radial_len"]
    ax.plot([z["wall_x"], z["wall_x"] + L * math.sin(psi)], [z["top_y"], z["top_y"] - L * math.cos(psi)],
            "g-", lw=2, label="radial: %.1f deg to vertical%s" % (z["psi"], "" if z["radial_found"] else " (not significant)"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(os.path.splitext(os.path.basename(path))[0])
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.splitext(path)[0] + ".png", dpi=110)
    plt.close(fig)
