"""A demd result file (result.h5, layout in docs/results.md) as an xarray Dataset.

:func:`open_dataset` reads the series (one variable per column on the dimension ``sample``)
and, for one frame, its grains (dimension ``grain``), its contacts (dimension ``contact``) and
its grids (dimensions ``y_NAME``, ``x_NAME``, coordinates at the window centres [m]). Every
variable carries its ``units``; the Dataset's attributes hold the normalised ``job``, the
``summary`` (JSON texts) and the frame's ``frame``, ``step``, ``time`` [s] and ``u_over_h``.
"""
from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING, Any, Dict, List, Union

import numpy as np

if TYPE_CHECKING:
    import xarray


def _text(v: Any) -> str:
    if isinstance(v, bytes):
        return v.decode("utf-8").rstrip("\x00")
    if isinstance(v, np.ndarray):
        return _text(v[()])
    return str(v)


def frame_names(f: Any) -> List[str]:
    """The frame groups of an open h5py File, in frame order (``"000000"``, ...)."""
    return sorted(f["frames"]) if "frames" in f else []


def open_dataset(path: Union[str, os.PathLike], frame: Union[int, str, None] = "last") -> "xarray.Dataset":
    """The result file at ``path`` as an ``xarray.Dataset``.

    Args:
        path: a demd ``result.h5``.
        frame: ``"last"``, ``"first"``, a frame number, or None (the series only).

    Raises:
        ValueError: not a demd result file, or no such frame.
    """
    import h5py
    import xarray as xr

    with h5py.File(path, "r") as f:
        if _text(f.attrs.get("format", b"")) != "demd-result":
            raise ValueError(f"{path} is not a demd result file")
        data: Dict[str, Any] = {}
        coords: Dict[str, Any] = {}
        for name in f["series"] if "series" in f else []:
            ds = f["series"][name]
            data[name] = xr.Variable("sample", ds[()], {"units": _text(ds.attrs.get("units", ""))})
        attrs: Dict[str, Any] = {"job": _text(f["job"][()]) if "job" in f else "{}",
                                 "summary": _text(f["summary"][()]) if "summary" in f else "{}",
                                 "format_version": int(f.attrs.get("format_version", 0))}
        names = frame_names(f)
        if frame is not None and names:
            if frame == "last":
                key = names[-1]
            elif frame == "first":
                key = names[0]
            else:
                key = "%06d" % int(frame)
                if key not in names:
                    raise ValueError(f"{path} has no frame {frame}; frames: {[int(n) for n in names]}")
            g = f["frames"][key]
            for a in ("index", "step", "time", "u_over_h", "layer_depth", "n_grains", "n_contacts"):
                if a in g.attrs:
                    attrs["frame" if a == "index" else a] = g.attrs[a].item()
            for group, dim in (("grains", "grain"), ("contacts", "contact")):
                if group not in g:
                    continue
                for name, ds in g[group].items():
                    if ds.ndim != 1 or name == "vertex":
                        continue  # the (n x 3) XDMF copies and the connectivity
                    data[f"{group}_{name}" if group == "contacts" else name] = xr.Variable(
                        dim, ds[()], {"units": _text(ds.attrs.get("units", ""))})
            if "grids" in g:
                for name, ds in g["grids"].items():
                    ny, nx = ds.shape
                    ox, oy = (float(v) for v in ds.attrs["origin"])
                    sx, sy = (float(v) for v in ds.attrs["spacing"])
                    coords[f"x_{name}"] = xr.Variable(f"x_{name}", ox + sx * np.arange(nx), {"units": "m"})
                    coords[f"y_{name}"] = xr.Variable(f"y_{name}", oy + sy * np.arange(ny), {"units": "m"})
                    data[name] = xr.Variable((f"y_{name}", f"x_{name}"), ds[()],
                                             {"units": _text(ds.attrs.get("units", ""))})
            for name in ("vortices", "shear_zones"):
                if name in g:
                    attrs[name] = _text(g[name][()])
    return xr.Dataset(data, coords=coords, attrs=attrs)


def job_of(ds: "xarray.Dataset") -> Dict[str, Any]:
    """The normalised job stored in a Dataset from :func:`open_dataset`."""
    return json.loads(ds.attrs["job"])


def summary_of(ds: "xarray.Dataset") -> Dict[str, Any]:
    """The run's summary stored in a Dataset from :func:`open_dataset`."""
    return json.loads(ds.attrs["summary"])
