#!/usr/bin/python3
"""figures.py: turn a demd result file (result.h5, layout in docs/results.md) into PNG figures
in the spirit of the paper's figures 2-8.

    /usr/bin/python3 scripts/figures.py RESULT.h5 --out DIR [--frame N ...] [--all-frames]

Figures (each skipped with a message when its data is missing):
    K_vs_u_over_h.png                 series K against u_over_h
    contacts_vs_u_over_h.png          series contacts against u_over_h
    frame_NNNNNN_rotation_classes.png grains as discs coloured by rotation class
    frame_NNNNNN_rotation_map.png     grid "rotation" (omega^c) [deg]
    frame_NNNNNN_void_ratio_map.png   grid "void_ratio"
    frame_NNNNNN_force_network.png    contacts, width ~ fn, red above mean fn, green below
    frame_NNNNNN_displacement.png     displacement fluctuations (d - mean d), vortices circled

By default the last frame is drawn. Exit status: 0 when at least one figure was written,
1 when none could be, 2 on a bad command line or unreadable file.

Uses the Debian packages python3-h5py, python3-numpy, python3-matplotlib (run it with
/usr/bin/python3). `--self-test` writes a small synthetic result file and draws it.
"""
import argparse
import json
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

try:
    import h5py
except ImportError:  # pragma: no cover
    sys.stderr.write("figures.py: h5py is missing; run with /usr/bin/python3 "
                     "(Debian python3-h5py)\n")
    sys.exit(2)

# The paper's rotation classes (omega positive clockwise, degrees).
ROT_CLASSES = [
    # (label, colour, lower bound (exclusive), upper bound (inclusive))
    (r"$\omega < -30°$", "#1f4fd1", -np.inf, -30.0),
    (r"$-30° \leq \omega < -5°$", "#d0d0d0", -30.0, -5.0),
    (r"$-5° \leq \omega \leq 5°$", "#909090", -5.0, 5.0),
    (r"$5° < \omega \leq 30°$", "#404040", 5.0, 30.0),
    (r"$\omega > 30°$", "#d62020", 30.0, np.inf),
]


def rotation_class(omega):
    """Index into ROT_CLASSES for each omega [deg]."""
    omega = np.asarray(omega, dtype=float)
    cls = np.full(omega.shape, 2, dtype=int)
    cls[omega < -30] = 0
    cls[(omega >= -30) & (omega < -5)] = 1
    cls[(omega > 5) & (omega <= 30)] = 3
    cls[omega > 30] = 4
    return cls


def note(msg):
    print("figures.py: " + msg)


def as_text(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.shape == ():
        return as_text(v[()])
    if isinstance(v, np.bytes_):
        return bytes(v).decode("utf-8", "replace")
    return str(v)


def read_json(group, name):
    if group is None or name not in group:
        return None
    try:
        return json.loads(as_text(group[name][()]))
    except (ValueError, TypeError) as e:
        note("cannot parse %s/%s as JSON (%s)" % (group.name, name, e))
        return None


def get(group, path):
    """The dataset at path as a numpy array, or None."""
    if group is None:
        return None
    try:
        if path not in group:
            return None
        return np.asarray(group[path][()])
    except (KeyError, OSError, ValueError):
        return None


def units_of(group, path, default=""):
    try:
        return as_text(group[path].attrs.get("units", default))
    except (KeyError, OSError):
        return default


def save(fig, out_dir, name, written):
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    written.append(path)
    note("wrote " + path)


def frame_title(fr):
    uh = fr.attrs.get("u_over_h")
    return "%s  u/h = %.4g" % (fr.name.split("/")[-1], float(uh)) if uh is not None \
        else fr.name.split("/")[-1]


def grain_limits(ax, x, y, r):
    pad = float(np.max(r)) if len(r) else 0.0
    ax.set_xlim(float(np.min(x - r)) - pad, float(np.max(x + r)) + pad)
    ax.set_ylim(float(np.min(y - r)) - pad, float(np.max(y + r)) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


# --- series figures --------------------------------------------------------------------------

def fig_series(f, out_dir, written, yname, ylabel, fname):
    s = f.get("series")
    if s is None:
        note("skipping %s: no /series" % fname)
        return
    u, y = get(s, "u_over_h"), get(s, yname)
    if u is None or y is None:
        note("skipping %s: /series lacks %s" % (
            fname, " and ".join(n for n, v in (("u_over_h", u), (yname, y)) if v is None)))
        return
    if u.shape != y.shape or u.size == 0:
        note("skipping %s: u_over_h and %s have shapes %s and %s" % (fname, yname, u.shape,
                                                                     y.shape))
        return
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(u, y, "k-", lw=1.2)
    ax.set_xlabel("u/h")
    unit = units_of(s, yname)
    ax.set_ylabel(ylabel + ("" if unit in ("", "1", "-") else " [%s]" % unit))
    ax.grid(True, lw=0.3, alpha=0.5)
    save(fig, out_dir, fname, written)


# --- frame figures ---------------------------------------------------------------------------

def fig_rotation_classes(fr, out_dir, written, tag):
    g = fr.get("grains")
    x, y, r, om = (get(g, k) for k in ("x", "y", "r", "omega_deg"))
    if any(v is None for v in (x, y, r, om)) or x.size == 0:
        note("skipping rotation classes of %s: grains x, y, r or omega_deg missing" % tag)
        return
    cls = rotation_class(om)
    fig, ax = plt.subplots(figsize=(8, 8 * max(0.3, np.ptp(y) / max(np.ptp(x), 1e-300))))
    patches = [Circle((a, b), c) for a, b, c in zip(x, y, r)]
    colours = [ROT_CLASSES[c][1] for c in cls]
    ax.add_collection(PatchCollection(patches, facecolor=colours, edgecolor="none"))
    grain_limits(ax, x, y, r)
    from matplotlib.patches import Patch
    handles = [Patch(color=c[1], label="%s (%d)" % (c[0], int(np.sum(cls == k))))
               for k, c in enumerate(ROT_CLASSES)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
    ax.set_title("grain rotation classes, " + frame_title(fr))
    save(fig, out_dir, tag + "_rotation_classes.png", written)


def fig_grid(fr, out_dir, written, tag, name, label, cmap):
    grids = fr.get("grids")
    d = get(grids, name)
    if d is None:
        note("skipping %s map of %s: no grids/%s" % (name, tag, name))
        return
    if d.ndim != 2 or d.size == 0:
        note("skipping %s map of %s: grid has shape %s" % (name, tag, d.shape))
        return
    ds = grids[name]
    origin = np.asarray(ds.attrs.get("origin", [0.0, 0.0]), dtype=float).ravel()
    spacing = np.asarray(ds.attrs.get("spacing", [1.0, 1.0]), dtype=float).ravel()
    if origin.size != 2 or spacing.size != 2:
        note("skipping %s map of %s: bad origin/spacing attributes" % (name, tag))
        return
    ny, nx = d.shape
    # values are samples at origin + (i, k) * spacing (window centres): pixel centres there
    extent = [origin[0] - 0.5 * spacing[0], origin[0] + (nx - 0.5) * spacing[0],
              origin[1] - 0.5 * spacing[1], origin[1] + (ny - 0.5) * spacing[1]]
    fig, ax = plt.subplots(figsize=(8, 8 * max(0.3, (ny * spacing[1]) / (nx * spacing[0]))))
    kw = {}
    if name == "rotation":
        m = float(np.nanmax(np.abs(d))) if np.isfinite(d).any() else 1.0
        kw = dict(vmin=-m or -1, vmax=m or 1)
    im = ax.imshow(d, origin="lower", extent=extent, cmap=cmap, interpolation="nearest", **kw)
    unit = units_of(grids, name)
    cb = fig.colorbar(im, ax=ax, shrink=0.8)
    cb.set_label(label + ("" if unit in ("", "1", "-") else " [%s]" % unit))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("%s, %s" % (label, frame_title(fr)))
    save(fig, out_dir, "%s_%s_map.png" % (tag, name), written)


def fig_force_network(fr, out_dir, written, tag):
    g, c = fr.get("grains"), fr.get("contacts")
    x, y, r = get(g, "x"), get(g, "y"), get(g, "r")
    i, j, fn = get(c, "i"), get(c, "j"), get(c, "fn")
    if any(v is None for v in (x, y, i, j, fn)):
        note("skipping force network of %s: grains x,y or contacts i,j,fn missing" % tag)
        return
    if fn.size == 0:
        note("skipping force network of %s: no contacts" % tag)
        return
    i, j = i.astype(np.int64), j.astype(np.int64)
    ok = (i >= 0) & (i < x.size) & (j >= 0) & (j < x.size)
    if not ok.all():
        note("force network of %s: ignoring %d contacts with bad grain indices"
             % (tag, int(np.sum(~ok))))
        i, j, fn = i[ok], j[ok], fn[ok]
    mean = float(np.mean(fn))
    strong = fn > mean
    fmax = float(np.max(fn)) if fn.size else 1.0
    widths = 0.2 + 3.0 * fn / (fmax if fmax > 0 else 1.0)
    segs = np.stack([np.stack([x[i], y[i]], 1), np.stack([x[j], y[j]], 1)], 1)
    fig, ax = plt.subplots(figsize=(8, 8 * max(0.3, np.ptp(y) / max(np.ptp(x), 1e-300))))
    for sel, colour, label in ((~strong, "#2ca02c", "fn ≤ mean"), (strong, "#d62020",
                                                                    "fn > mean")):
        if sel.any():
            ax.add_collection(LineCollection(segs[sel], linewidths=widths[sel], colors=colour,
                                             label="%s (%d)" % (label, int(sel.sum()))))
    grain_limits(ax, x, y, r if r is not None else np.zeros_like(x))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
    ax.set_title("contact forces (mean fn = %.3g N), %s" % (mean, frame_title(fr)))
    save(fig, out_dir, tag + "_force_network.png", written)


def fig_displacement(fr, out_dir, written, tag):
    g = fr.get("grains")
    x, y, dx, dy, r = (get(g, k) for k in ("x", "y", "dx", "dy", "r"))
    if any(v is None for v in (x, y, dx, dy)) or x.size == 0:
        note("skipping displacement fluctuations of %s: grains x, y, dx or dy missing" % tag)
        return
    fx, fy = dx - np.mean(dx), dy - np.mean(dy)
    fig, ax = plt.subplots(figsize=(8, 8 * max(0.3, np.ptp(y) / max(np.ptp(x), 1e-300))))
    mag = np.hypot(fx, fy)
    if np.max(mag) > 0:
        ax.quiver(x, y, fx, fy, angles="xy", scale_units="xy",
                  scale=float(np.max(mag)) / (2.0 * float(np.median(r)) if r is not None
                                              and r.size else 1.0),
                  width=0.002, color="k")
    else:
        note("displacement fluctuations of %s are all zero" % tag)
    vort = read_json(fr, "vortices")
    nv = 0
    if isinstance(vort, list):
        for v in vort:
            try:
                vx, vy, dia = float(v["x"]), float(v["y"]), float(v["diameter"])
            except (KeyError, TypeError, ValueError):
                note("ignoring a vortex entry without x, y, diameter: %r" % (v,))
                continue
            ax.add_patch(Circle((vx, vy), dia / 2, fill=False, ec="#d62020", lw=1.5, ls="--"))
            sense = v.get("sense") if isinstance(v, dict) else None
            if sense is not None:
                ax.annotate(str(sense), (vx, vy + dia / 2), color="#d62020", ha="center",
                            va="bottom", fontsize=8)
            nv += 1
    elif vort is not None:
        note("vortices of %s are not a JSON list; not drawn" % tag)
    grain_limits(ax, x, y, r if r is not None else np.zeros_like(x))
    ax.set_title("displacement fluctuations (%d vortices), %s" % (nv, frame_title(fr)))
    save(fig, out_dir, tag + "_displacement.png", written)


# --- driver ----------------------------------------------------------------------------------

def frame_groups(f):
    fr = f.get("frames")
    if fr is None:
        return {}
    out = {}
    for name in fr:
        if name.isdigit():
            out[int(name)] = fr[name]
    return dict(sorted(out.items()))


def make_figures(path, out_dir, frames=None, all_frames=False):
    """Writes the figures; returns the list of files written."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    with h5py.File(path, "r") as f:
        fmt = as_text(f.attrs.get("format", ""))
        if fmt != "demd-result":
            note("warning: %s has /format = %r, not 'demd-result'; trying anyway" % (path, fmt))
        fig_series(f, out_dir, written, "K", "K", "K_vs_u_over_h.png")
        fig_series(f, out_dir, written, "contacts", "contacts", "contacts_vs_u_over_h.png")
        groups = frame_groups(f)
        if not groups:
            note("skipping frame figures: no /frames/NNNNNN groups")
            return written
        if all_frames:
            chosen = list(groups)
        elif frames:
            chosen = []
            for n in frames:
                k = list(groups)[n] if n < 0 and -n <= len(groups) else n
                if k in groups:
                    chosen.append(k)
                else:
                    note("skipping frame %d: not in the file (frames %s)" % (n, list(groups)))
        else:
            chosen = [list(groups)[-1]]
        for k in chosen:
            fr = groups[k]
            tag = "frame_%06d" % k
            for fn in (fig_rotation_classes, fig_force_network, fig_displacement):
                try:
                    fn(fr, out_dir, written, tag)
                except Exception as e:  # keep going with the other figures
                    note("skipping %s of %s: %s: %s" % (fn.__name__, tag, type(e).__name__, e))
                    plt.close("all")
            for name, label, cmap in (("rotation", r"$\omega^c$", "RdBu_r"),
                                      ("void_ratio", "void ratio", "viridis")):
                try:
                    fig_grid(fr, out_dir, written, tag, name, label, cmap)
                except Exception as e:
                    note("skipping %s map of %s: %s: %s" % (name, tag, type(e).__name__, e))
                    plt.close("all")
    return written


def self_test(out_dir):
    """Writes a small synthetic result with h5py (same layout) and draws it."""
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "selftest.h5")
    rng = np.random.default_rng(1)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = np.bytes_(b"demd-result")
        f.attrs["format_version"] = np.int32(1)
        s = f.create_group("series")
        u = np.linspace(0, 0.1, 21)
        for name, v in (("u_over_h", u), ("K", 0.3 + u), ("contacts", 100 - 50 * u)):
            s.create_dataset(name, data=v).attrs["units"] = np.bytes_(b"1")
        fr = f.create_group("frames/000000")
        fr.attrs["u_over_h"] = 0.1
        n = 60
        x, y = rng.uniform(0, 0.05, n), rng.uniform(0, 0.02, n)
        g = fr.create_group("grains")
        for name, v in (("x", x), ("y", y), ("r", np.full(n, 0.001)),
                        ("omega_deg", rng.uniform(-60, 60, n)), ("dx", rng.normal(0, 1e-5, n)),
                        ("dy", rng.normal(0, 1e-5, n))):
            g.create_dataset(name, data=v)
        c = fr.create_group("contacts")
        c.create_dataset("i", data=np.arange(n - 1, dtype=np.uint32))
        c.create_dataset("j", data=np.arange(1, n, dtype=np.uint32))
        c.create_dataset("fn", data=rng.uniform(0, 2, n - 1))
        gr = fr.create_group("grids")
        d = gr.create_dataset("rotation", data=rng.uniform(-40, 40, (4, 10)))
        d.attrs["origin"], d.attrs["spacing"] = [0.0, 0.0], [0.005, 0.005]
        # no void_ratio: that figure must be skipped with a message
        fr.create_dataset("vortices", data=np.bytes_(
            b'[{"x":0.025,"y":0.01,"diameter":0.01,"sense":"ccw"}]'))
    written = make_figures(path, out_dir)
    expected = 6  # K, contacts, classes, force network, displacement, rotation map
    ok = len(written) == expected and all(os.path.getsize(p) > 0 for p in written)
    note("self-test %s: %d of %d figures" % ("passed" if ok else "FAILED", len(written),
                                             expected))
    return 0 if ok else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result", nargs="?", help="result .h5 file")
    ap.add_argument("--out", default=None, help="output directory for the PNGs")
    ap.add_argument("--frame", type=int, action="append",
                    help="frame number to draw (repeatable; negative counts from the end); "
                         "default: the last frame")
    ap.add_argument("--all-frames", action="store_true", help="draw every frame")
    ap.add_argument("--self-test", action="store_true",
                    help="write a synthetic result into --out and draw it")
    a = ap.parse_args(argv)
    if a.self_test:
        return self_test(a.out or "figures_selftest")
    if not a.result or not a.out:
        ap.error("RESULT.h5 and --out DIR are required")
    if not os.path.isfile(a.result):
        sys.stderr.write("figures.py: %s: no such file\n" % a.result)
        return 2
    try:
        written = make_figures(a.result, a.out, a.frame, a.all_frames)
    except OSError as e:
        sys.stderr.write("figures.py: cannot read %s: %s\n" % (a.result, e))
        return 2
    if not written:
        note("no figures written")
        return 1
    note("%d figures in %s" % (len(written), a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
