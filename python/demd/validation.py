"""Local validation of a job against the scene catalog the daemon serves (GET /api/v1/scenes).

:func:`check_submission` finds the problems the daemon's ``POST /api/v1/jobs`` reports with 422
``invalid-job``, with the same JSON pointers, the same messages and in the same order: it runs
the checks of ``api::validate_job`` (api/job_schema.cc) on the catalog's table of fields (each
field's pointer, type, range text, bounds and choices), including the checks across fields,
and the daemon's own check of ``priority``. What only the daemon knows is left to it: its limits
(``--max-particles``, the step limit: 422 ``limits-exceeded``) and which packings a job may read.
"""
from __future__ import annotations

import math
import re
from typing import Any, Dict, List, Mapping, Optional

Problem = Dict[str, str]
Catalog = Mapping[str, Any]

PRIORITY_MESSAGE = "priority must be an integer from -1000 to 1000 (higher runs first; default 0)"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _escape(key: str) -> str:
    """RFC 6901: ``~`` as ``~0``, ``/`` as ``~1``."""
    return key.replace("~", "~0").replace("/", "~1")


def _tokens(pointer: str) -> List[str]:
    return [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]


_MISSING = object()
_TAG = re.compile(r"[A-Za-z0-9_.:-]+")


def _get(obj: Any, pointer: str) -> Any:
    """The value at ``pointer``, or _MISSING when a member on the way is absent or not an object
    (what the daemon's json_pointer ``contains`` finds for the job's object-only fields)."""
    for t in _tokens(pointer):
        if not isinstance(obj, dict) or t not in obj:
            return _MISSING
        obj = obj[t]
    return obj


def _set(obj: Dict[str, Any], pointer: str, value: Any) -> None:
    toks = _tokens(pointer)
    for t in toks[:-1]:
        obj = obj.setdefault(t, {})
    obj[toks[-1]] = value


def _scene_names(catalog: Catalog) -> List[str]:
    return [s["name"] for s in catalog["scenes"]]


def _scene(catalog: Catalog, name: str) -> Mapping[str, Any]:
    for s in catalog["scenes"]:
        if s["name"] == name:
            return s
    raise KeyError(name)


def _in_range(f: Mapping[str, Any], v: float) -> bool:
    if not math.isfinite(v):
        return False
    lo = f["minimum"]
    hi = f.get("maximum", math.inf)
    if (not v > lo) if f["exclusive_minimum"] else (not v >= lo):
        return False
    if (not v < hi) if f["exclusive_maximum"] else (not v <= hi):
        return False
    return True


def _check_value(f: Mapping[str, Any], v: Any, errs: List[Problem]) -> None:
    p, rng, t = f["pointer"], f["range"], f["type"]

    def add(pointer: str, message: str) -> None:
        errs.append({"pointer": pointer, "message": message})

    if t in ("number", "integer"):
        if not _is_number(v):
            add(p, "must be a number in " + rng)
            return
        if t == "integer" and isinstance(v, float) and math.floor(v) != v:
            add(p, "must be an integer in " + rng)
            return
        if not _in_range(f, float(v)):
            add(p, "must be in " + rng)
    elif t == "boolean":
        if not isinstance(v, bool):
            add(p, "must be true or false")
    elif t == "tags":
        tag_rule = "1 to %d characters from A-Z a-z 0-9 _ . : -" % f["max_length"]
        if not isinstance(v, list):
            add(p, "must be an array of tags: " + rng)
            return
        if len(v) > f["max_items"]:
            add(p, "must have at most %d tags" % f["max_items"])
            return
        for k, x in enumerate(v):
            if not (isinstance(x, str) and 0 < len(x) <= f["max_length"] and _TAG.fullmatch(x)):
                add(f"{p}/{k}", "must be a tag of " + tag_rule)
            elif x in v[:k]:
                add(f"{p}/{k}", f'repeats the tag "{x}"')
    elif t == "string" and "max_length" in f:  # a job's name
        if not isinstance(v, str):
            add(p, "must be a string of " + rng)
        elif len(v) > f["max_length"]:
            add(p, "must be at most %d characters" % f["max_length"])
        elif any(ord(c) < 0x20 or ord(c) == 0x7F for c in v):
            add(p, "must not contain control characters")
    elif t == "string" and "enum" in f:
        if not isinstance(v, str) or v not in f["enum"]:
            add(p, "must be " + rng)
    elif t == "string":
        if not isinstance(v, str):
            add(p, "must be a string")
        elif len(v.encode("utf-8")) > 4096:
            add(p, "must be at most 4096 characters")
    elif t == "array":
        if not isinstance(v, list):
            add(p, "must be an array of numbers in " + rng)
            return
        if len(v) > 1000:
            add(p, "must have at most 1000 elements")
            return
        for k, x in enumerate(v):
            if not _is_number(x) or not _in_range(f, float(x)):
                add(f"{p}/{k}", "must be a number in " + rng)


def _check_unknown(obj: Mapping[str, Any], prefix: str, pointers: List[str],
                   errs: List[Problem]) -> None:
    # members in the daemon's order (its JSON objects keep their keys sorted)
    for key in sorted(obj):
        if prefix == "" and key == "scene":
            continue
        p = prefix + "/" + _escape(key)
        if p in pointers:
            continue
        if any(fp.startswith(p + "/") for fp in pointers):
            if not isinstance(obj[key], dict):
                errs.append({"pointer": p, "message": "must be an object"})
            else:
                _check_unknown(obj[key], p, pointers, errs)
            continue
        errs.append({"pointer": p, "message": "unknown field"})


def normalize_job(job: Mapping[str, Any], catalog: Catalog) -> Dict[str, Any]:
    """The job with every default filled in, as the daemon normalises it (``normalize_job``):
    the fields' defaults, the grain-size preset's fields (d50, count, the settling), the
    accuracy preset's dt_safety and (earth_pressure) wall velocity and mass scaling where the job
    leaves them out.
    Precondition: :func:`validate_job` found no problem."""
    name = job["scene"]
    scene = _scene(catalog, name)
    out: Dict[str, Any] = {"scene": name}
    for f in scene["fields"]:
        v = _get(job, f["pointer"])
        _set(out, f["pointer"], f["default"] if v is _MISSING else v)

    def given(ptr: str) -> bool:
        return _get(job, ptr) is not _MISSING

    if name == "earth_pressure" and "presets" in scene:
        preset = scene["presets"].get(out["params"]["preset"], {})
        for k, v in preset.items():
            if not given("/params/" + k):
                out["params"][k] = v
    acc = scene["accuracy_presets"].get(out["numerics"]["preset"], scene["accuracy_presets"]["default"])
    if out["numerics"]["dt_safety"] == 0:
        out["numerics"]["dt_safety"] = acc["dt_safety"]
    if name == "earth_pressure":
        if not given("/params/wall_velocity"):
            out["params"]["wall_velocity"] = acc["wall_velocity"]
        if not given("/numerics/mass_scaling"):
            out["numerics"]["mass_scaling"] = acc["mass_scaling"]
        # the preset's two dampings together, only where the job gives neither (job_schema.cc)
        if "damping" in acc and not given("/numerics/damping") and not given("/numerics/contact_damping"):
            out["numerics"]["damping"] = acc["damping"]
            out["numerics"]["contact_damping"] = acc["contact_damping"]
    return out


def _pwave_estimate(n: Mapping[str, Any]) -> float:
    """The daemon's P-wave time step estimate [s]: smallest possible radius over
    sqrt(E_c / (density x mass_scaling)) (api/job_schema.cc, core pwave_dt)."""
    p = n["params"]
    rmin = p["r_min"] if n["scene"] == "box_settle" else 0.25 * p["d50"]
    rho = p["material"]["density"] * n["numerics"]["mass_scaling"]
    return rmin / math.sqrt(p["material"]["E_c"] / rho)


def validate_job(job: Any, catalog: Catalog) -> List[Problem]:
    """Every problem of ``job`` (without ``priority``, which the daemon checks first) as
    ``{"pointer", "message"}``, in the daemon's order; empty when the job is valid."""
    if not isinstance(job, dict):
        return [{"pointer": "", "message": "the job must be a JSON object"}]
    names = _scene_names(catalog)
    quoted = " ".join(f'"{n}"' for n in names)
    if "scene" not in job:
        return [{"pointer": "/scene", "message": "required: one of " + quoted}]
    if not isinstance(job["scene"], str):
        return [{"pointer": "/scene", "message": "must be a string"}]
    name = job["scene"]
    if name not in names:
        return [{"pointer": "/scene", "message": f'unknown scene "{name}"; one of {quoted}'}]
    fields = _scene(catalog, name)["fields"]
    errs: List[Problem] = []
    _check_unknown(job, "", [f["pointer"] for f in fields], errs)
    for f in fields:
        v = _get(job, f["pointer"])
        if v is not _MISSING:
            _check_value(f, v, errs)
    if errs:
        return errs
    n = normalize_job(job, catalog)
    p = n["params"]
    # the dashpot is in the layer's planar law only; where the preset brought it, the preset
    spatial = ((name == "box_settle" and not p["planar"]) or name == "triaxial"
               or (name == "earth_pressure" and p["layer"] == "walls"))
    if spatial and n["numerics"].get("contact_damping", 0) > 0:
        if _get(job, "/numerics/contact_damping") is not _MISSING:
            errs.append({"pointer": "/numerics/contact_damping",
                         "message": "must be 0 for a 3D scene (the dashpot is in the one-grain layer's planar law only)"})
        else:
            errs.append({"pointer": "/numerics/preset",
                         "message": "this preset's contact dashpot needs the one-grain layer's planar step (a 3D scene has none)"})
    if name == "box_settle":
        if p["r_max"] < p["r_min"]:
            errs.append({"pointer": "/params/r_max", "message": "must be >= /params/r_min"})
        if len(p["box"]) != 3:
            errs.append({"pointer": "/params/box", "message": "must have 3 elements [x, y, z] m"})
        else:
            for k in range(2 if p["planar"] else 3):
                if p["box"][k] < 2 * p["r_max"]:
                    errs.append({"pointer": f"/params/box/{k}",
                                 "message": "must be at least 2 r_max (grains larger than the box)"})
    elif name == "earth_pressure":
        d50 = p["d50"]
        if p["height"] < 10 * d50:
            errs.append({"pointer": "/params/height", "message": "must be at least 10 d50"})
        if p["length"] < 10 * d50:
            errs.append({"pointer": "/params/length", "message": "must be at least 10 d50"})
    dt = n["numerics"]["dt"]
    if dt > 0:
        est = _pwave_estimate(n)
        if dt > est:
            errs.append({"pointer": "/numerics/dt",
                         "message": "must be at most the stable estimate %g s (P-wave time of "
                                    "the smallest grain)" % est})
    return errs


def check_submission(body: Any, catalog: Catalog) -> Optional[Dict[str, Any]]:
    """The 422 problem the daemon would answer ``POST /api/v1/jobs`` with ``body`` for its
    schema (type, title, status, detail, errors), or None when it has none."""
    def problem(errs: List[Problem]) -> Dict[str, Any]:
        n = len(errs)
        return {"type": "urn:demd:problem:invalid-job", "title": "Invalid Job", "status": 422,
                "detail": f"the job has {n} problem" + ("" if n == 1 else "s"), "errors": errs}

    if not isinstance(body, dict):
        return problem([{"pointer": "", "message": "a job must be a JSON object"}])
    job = dict(body)
    if "priority" in job:
        pr = job.pop("priority")
        if not (isinstance(pr, int) and not isinstance(pr, bool) and -1000 <= pr <= 1000):
            return problem([{"pointer": "/priority", "message": PRIORITY_MESSAGE}])
    errs = validate_job(job, catalog)
    return problem(errs) if errs else None
