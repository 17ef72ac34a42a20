"""The demd client: jobs, their event streams and their results as arrays.

    import demd
    c = demd.Client("http://127.0.0.1:8080")
    job = c.submit({"scene": "earth_pressure", "numerics": {"preset": "fast"}})
    c.wait(job["id"], progress=True)
    df = c.series(job["id"])                # pandas DataFrame, one column per series column
    rot = c.field(job["id"], "rotation")    # a Grid: values (ny, nx) numpy array, x, y [m]
    f = c.result(job["id"])                 # result.h5 opened with h5py

Threads: a Client keeps no connection between requests (each opens its own), so threads may share one.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, Iterator, List, Mapping, Optional, Union

import numpy as np
import requests

from . import validation
from .errors import InvalidJob, JobFailed, ProblemError, StreamError
from .events import Event, SseParser

if TYPE_CHECKING:
    import pandas

JobRecord = Dict[str, Any]

FIELD_NAMES = ("rotation", "void_ratio", "particles", "contacts", "vortices")
PAGE_SIZE = 500  # jobs per request of Client.jobs (the daemon's largest page)


@dataclass(frozen=True)
class Grid:
    """A field sampled on a regular lattice of window centres (``rotation``, ``void_ratio``).

    Attributes:
        values: (ny, nx) array; ``values[k, i]`` is the value at ``(x[i], y[k])``; NaN where a
            window holds no grain. Units in ``units`` (rotation: deg, void_ratio: -).
        counts: (ny, nx) grains per window.
        x: (nx,) window centres in x [m].
        y: (ny,) window centres in y [m].
        window: the averaging window [m].
        units: the values' unit.
        frame: the frame number it belongs to.
    """

    values: np.ndarray
    counts: np.ndarray
    x: np.ndarray
    y: np.ndarray
    window: float
    units: str
    frame: int


class Client:
    """A connection to one demd daemon.

    Args:
        url: the daemon's address; default ``$DEMD_URL`` or ``http://127.0.0.1:8080``.
        token: the bearer token of a daemon run with ``--token-file``; default ``$DEMD_TOKEN``.
        timeout: seconds to wait for a connection and for each answer (an event stream's
            keep-alive comes every 10 s, so a stream waits at least 30 s between bytes).
    """

    def __init__(self, url: Optional[str] = None, token: Optional[str] = None,
                 timeout: float = 30.0) -> None:
        self.url = (url or os.environ.get("DEMD_URL") or "http://127.0.0.1:8080").rstrip("/")
        self.token = token if token is not None else os.environ.get("DEMD_TOKEN") or None
        self.timeout = timeout
        # headers sent with every request; each request opens its own connection (on a loopback
        # or cluster network the connect costs well under a millisecond against a job's seconds)
        self._headers: Dict[str, str] = {"Authorization": f"Bearer {self.token}"} if self.token else {}
        self._catalog: Optional[Dict[str, Any]] = None

    # ---- plumbing ---------------------------------------------------------------------------

    def _request(self, method: str, path: str, **kw: Any) -> requests.Response:
        """The response to one request; a status of 300 or more raises its ProblemError."""
        kw.setdefault("timeout", self.timeout)
        kw["headers"] = {**self._headers, **(kw.get("headers") or {})}
        res = requests.request(method, self.url + path, **kw)
        if res.status_code >= 300:
            raise _problem(res)
        return res

    def _json(self, method: str, path: str, **kw: Any) -> Any:
        return self._request(method, path, **kw).json()

    def request(self, method: str, path: str, **kw: Any) -> Any:
        """Any route of the API (``path`` from ``/api/v1/...``; ``GET /api/v1/openapi.json``
        lists them), for those this class has no method for: the parsed JSON of the answer,
        its text when it is not JSON, None when it has no body. ``kw`` goes to
        ``requests`` (``json=``, ``params=``, ``headers=``, ``data=``). Refusals raise their
        ProblemError."""
        res = self._request(method, path, **kw)
        if not res.content:
            return None
        try:
            return res.json()
        except ValueError:
            return res.text

    # ---- the daemon -------------------------------------------------------------------------

    def health(self) -> Dict[str, Any]:
        """``GET /api/v1/health``: status, uptime, queue and storage."""
        return self._json("GET", "/api/v1/health")

    def scenes(self, refresh: bool = False) -> Dict[str, Any]:
        """``GET /api/v1/scenes``: the scene catalog (each scene's fields, defaults, presets)
        and the job's JSON Schema (``schema``). Kept after the first call unless ``refresh``."""
        if self._catalog is None or refresh:
            self._catalog = self._json("GET", "/api/v1/scenes")
        return self._catalog

    def openapi(self) -> Dict[str, Any]:
        """``GET /api/v1/openapi.json``: the OpenAPI 3.1 description of the API."""
        return self._json("GET", "/api/v1/openapi.json")

    def default_job(self, scene: str) -> Dict[str, Any]:
        """The complete default job of ``scene`` (every field at its default)."""
        for s in self.scenes()["scenes"]:
            if s["name"] == scene:
                return dict(s["defaults"])
        raise KeyError(f"no scene {scene!r}; the daemon has "
                       + ", ".join(s["name"] for s in self.scenes()["scenes"]))

    # ---- jobs -------------------------------------------------------------------------------

    def validate(self, job: Mapping[str, Any]) -> List[Dict[str, str]]:
        """The problems the daemon would answer 422 ``invalid-job`` for, checked here against
        the served catalog: ``[{"pointer", "message"}, ...]``, empty when none (the daemon's
        limits and packing checks are its own)."""
        p = validation.check_submission(dict(job) if isinstance(job, Mapping) else job, self.scenes())
        return p["errors"] if p else []

    def submit(self, job: Mapping[str, Any], *, priority: Optional[int] = None,
               idempotency_key: Optional[str] = None, validate: bool = True,
               name: Optional[str] = None, tags: Optional[List[str]] = None) -> JobRecord:
        """``POST /api/v1/jobs``: queues ``job`` and returns the job object (``id``, ``state``,
        the normalised ``job``...).

        Args:
            job: the job JSON (``scene``, ``params``, ``numerics``, ``output``; defaults fill
                the rest).
            priority: queue priority -1000..1000 (higher first); sets the job's ``priority``.
            idempotency_key: submitting the same key and job again returns the first job.
            name: the job's name (at most 120 characters); sets the job's ``name``.
            tags: the job's tags (at most 16 of 1 to 40 characters from A-Z a-z 0-9 _ . : -);
                added to the job's ``tags``.
            validate: check the job here first (no request when it is invalid).

        Raises:
            InvalidJob: the job is invalid (``local`` True when found here; the messages are
                the daemon's), or over the daemon's limits.
            ProblemError: any other refusal (409 key reused, 503 queue full, ...).
        """
        body: Any = dict(job) if isinstance(job, Mapping) else job  # anything else: a 422
        if priority is not None and isinstance(body, dict):
            body["priority"] = priority
        if name is not None and isinstance(body, dict):
            body["name"] = name
        if tags and isinstance(body, dict):
            old = body.get("tags")
            body["tags"] = (list(old) if isinstance(old, list) else []) + list(tags)
        if validate:
            p = validation.check_submission(body, self.scenes())
            if p:
                raise InvalidJob(p["status"], p["type"], p["title"], p["detail"], p["errors"], local=True)
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else {}
        return self._json("POST", "/api/v1/jobs", json=body, headers=headers)

    def jobs(self, state: Optional[str] = None, limit: Optional[int] = None, *,
             tag: Optional[str] = None, search: Optional[str] = None) -> List[JobRecord]:
        """``GET /api/v1/jobs``, newest first, every page followed: all jobs (in ``state``,
        carrying ``tag``, whose name, a tag or id contains ``search``, where given), or the
        newest ``limit``."""
        out: List[JobRecord] = []
        cursor: Optional[str] = None
        while True:
            page = PAGE_SIZE if limit is None else max(1, min(PAGE_SIZE, limit - len(out)))
            params: Dict[str, Any] = {"limit": page}
            if state:
                params["state"] = state
            if tag:
                params["tag"] = tag
            if search:
                params["q"] = search
            if cursor:
                params["cursor"] = cursor
            r = self._json("GET", "/api/v1/jobs", params=params)
            out.extend(r["jobs"])
            cursor = r.get("next_cursor")
            if not cursor or (limit is not None and len(out) >= limit):
                return out

    def job(self, job_id: str) -> JobRecord:
        """``GET /api/v1/jobs/{id}``: the job object."""
        return self._json("GET", f"/api/v1/jobs/{job_id}")

    def cancel(self, job_id: str, wait: bool = True, timeout: float = 30.0) -> JobRecord:
        """``DELETE /api/v1/jobs/{id}``: cancels a queued or running job. The daemon answers
        within 3 s; with ``wait`` this then polls until the job is ``cancelled`` (or ended).

        Raises:
            Conflict: the job had already ended.
        """
        rec = self._json("DELETE", f"/api/v1/jobs/{job_id}")
        deadline = time.monotonic() + timeout
        while wait and rec["state"] not in ("cancelled", "succeeded", "failed"):
            if time.monotonic() > deadline:
                raise TimeoutError(f"job {job_id} is still {rec['state']} {timeout} s after cancel")
            time.sleep(0.1)
            rec = self.job(job_id)
        return rec

    def retry(self, job_id: str) -> JobRecord:
        """``POST /api/v1/jobs/{id}/retry``: queues a failed or cancelled job again."""
        return self._json("POST", f"/api/v1/jobs/{job_id}/retry")

    def delete_files(self, job_id: str) -> JobRecord:
        """``DELETE /api/v1/jobs/{id}/files``: removes an ended job's folder (the record stays)."""
        return self._json("DELETE", f"/api/v1/jobs/{job_id}/files")

    # ---- events -----------------------------------------------------------------------------

    def watch(self, job_id: Optional[str] = None, *, last_event_id: Optional[str] = None,
              progress: bool = False, max_reconnects: int = 100,
              reconnect_delay: Optional[float] = None,
              timeout: Optional[float] = None) -> Iterator[Event]:
        """The events of a job (``/api/v1/jobs/{id}/events``), or of every job when ``job_id``
        is None (``/api/v1/events``, until the caller stops), as :class:`Event` objects.

        A job's stream ends after its terminal ``state`` event. When the connection drops, or
        ends before that, it is opened again with ``Last-Event-ID`` set to the last event
        received, so no event is lost or repeated (while the daemon still keeps it: it keeps
        its last 10000; beyond that a ``gap`` event says how many were missed).

        Args:
            job_id: the job, or None for every job.
            last_event_id: resume after this event id (default: a job's stream from its start,
                the global stream from now).
            progress: show a tqdm progress bar (terminal or notebook) of the job's progress.
            max_reconnects: reconnections in a row without an event before giving up.
            reconnect_delay: seconds before reconnecting (default: the stream's ``retry``,
                2 s).
            timeout: raise TimeoutError once this many seconds have passed (looked at on
                every chunk the stream sends, its keep-alive comments included: at least every
                10 s).

        Raises:
            TimeoutError: ``timeout`` passed.
            StreamError: the stream could not be opened again ``max_reconnects`` times.
            ProblemError: the daemon refused the stream (404 unknown job, 503 too many streams).
        """
        bar = _ProgressBar(job_id) if progress else None
        path = f"/api/v1/jobs/{job_id}/events" if job_id else "/api/v1/events"
        last = last_event_id
        pending: List[Event] = []
        parser = SseParser(pending.append)
        failures = 0
        deadline = None if timeout is None else time.monotonic() + timeout

        def check_time() -> None:
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"the stream {path} did not end within {timeout} s")

        try:
            while True:
                check_time()
                headers = {"Accept": "text/event-stream"}
                if last is not None:
                    headers["Last-Event-ID"] = last
                ended = False
                try:
                    res = requests.get(self.url + path, headers={**self._headers, **headers},
                                       stream=True, timeout=(self.timeout, max(self.timeout, 30.0)))
                    if res.status_code != 200:
                        err = _problem(res)
                        res.close()
                        if res.status_code == 503 and failures < max_reconnects:
                            failures += 1
                            time.sleep(float(res.headers.get("Retry-After", "5")))
                            continue
                        raise err
                    with res:
                        for chunk in res.iter_content(chunk_size=None):
                            check_time()
                            parser.feed(chunk)
                            while pending:
                                ev = pending.pop(0)
                                failures = 0
                                if ev.id is not None:
                                    last = ev.id
                                if bar:
                                    bar.update(ev)
                                yield ev
                                if job_id and ev.terminal:
                                    ended = True
                            if ended:
                                return
                except (requests.ConnectionError, requests.exceptions.ChunkedEncodingError,
                        requests.Timeout):
                    pass  # dropped: open it again after the last event received
                parser.reset()
                pending.clear()
                failures += 1
                if failures > max_reconnects:
                    raise StreamError(f"the event stream {path} dropped {failures} times in a row")
                delay = reconnect_delay if reconnect_delay is not None else (parser.retry_ms or 2000) / 1000
                time.sleep(delay)
        finally:
            if bar:
                bar.close()

    def wait(self, job_id: str, *, progress: bool = False, timeout: Optional[float] = None,
             check: bool = False) -> JobRecord:
        """Follows the job's events until it ends and returns the job object.

        Args:
            progress: show a tqdm progress bar while waiting.
            timeout: give up after this many seconds (TimeoutError; see :meth:`watch`).
            check: raise :class:`JobFailed` unless the job succeeded.
        """
        for _ev in self.watch(job_id, progress=progress, timeout=timeout):
            pass
        rec = self.job(job_id)
        if check and rec["state"] != "succeeded":
            raise JobFailed(rec)
        return rec

    # ---- results ----------------------------------------------------------------------------

    def series(self, job_id: str) -> "pandas.DataFrame":
        """``GET /api/v1/jobs/{id}/series``: the series as a pandas DataFrame, one column per
        series column (earth_pressure: ``u_over_h``, ``K``, ..., then ``contacts``, ...,
        ``time``); ``df.attrs["units"]`` maps each column to its unit. It grows while the job
        runs."""
        import pandas as pd

        s = self._json("GET", f"/api/v1/jobs/{job_id}/series")
        rows = [[math.nan if v is None else v for v in r] for r in s["rows"]]
        df = pd.DataFrame(rows, columns=s["columns"], dtype=float)
        df.attrs["units"] = dict(zip(s["columns"], s["units"]))
        return df

    def frames(self, job_id: str) -> List[Dict[str, Any]]:
        """``GET /api/v1/jobs/{id}/frames``: every frame taken so far (``frame``, ``u_over_h``,
        ``step``, ``time`` [s], ``fields``, ``shear``...)."""
        return self._json("GET", f"/api/v1/jobs/{job_id}/frames")

    def field(self, job_id: str, name: str, frame: Union[int, str] = "latest") -> Any:
        """``GET /api/v1/jobs/{id}/fields/{name}?frame=``: one field of a frame, as arrays.

        Returns:
            ``rotation``, ``void_ratio``: a :class:`Grid`. ``particles``: a dict of (n,) numpy
            arrays (``id``, ``x``, ``y``, ``r`` [m], ``vx``, ``vy`` [m/s], ``omega_deg``,
            ``dx``, ``dy`` [m]) and ``frame``. ``contacts``: a dict of (nc,) arrays (``i``,
            ``j``, ``fn``, ``fx``, ``fy`` [N], ``strong``, ``chain_id``), ``mean_fn`` [N] and
            ``frame``. ``vortices``: a list of dicts (``x``, ``y``, ``diameter`` [m],
            ``sense``, ``circulation``).
        """
        if name not in FIELD_NAMES:
            raise ValueError(f"unknown field {name!r}; fields are {', '.join(FIELD_NAMES)}")
        res = self._request("GET", f"/api/v1/jobs/{job_id}/fields/{name}", params={"frame": str(frame)})
        n = int(res.headers.get("X-Demd-Frame", "-1"))
        d = res.json()
        if name in ("rotation", "void_ratio"):
            nx, ny = int(d["nx"]), int(d["ny"])
            vals = np.array([math.nan if v is None else v for v in d["values"]], dtype=float).reshape(ny, nx)
            counts = np.asarray(d["counts"], dtype=np.int64).reshape(ny, nx)
            x = d["origin"][0] + d["spacing"][0] * np.arange(nx)
            y = d["origin"][1] + d["spacing"][1] * np.arange(ny)
            return Grid(vals, counts, x, y, float(d["window"]), str(d["units"]), n)
        if name == "vortices":
            return d
        ints = {"id", "i", "j", "strong", "chain_id"}
        out: Dict[str, Any] = {"frame": n}
        for k, v in d.items():
            out[k] = np.asarray(v, dtype=np.int64 if k in ints else float) if isinstance(v, list) else v
        return out

    def download_result(self, job_id: str, path: Union[str, os.PathLike, None] = None,
                        format: str = "h5") -> Path:
        """``GET /api/v1/jobs/{id}/result``: saves ``result.h5`` (or ``format="xdmf"``:
        ``result.xdmf``) of a job that succeeded to ``path`` (default: ``ID-result.h5`` in the
        current folder) and returns the path. Written to a temporary name first."""
        ext = "xdmf" if format == "xdmf" else "h5"
        dest = Path(path) if path is not None else Path(f"{job_id}-result.{ext}")
        tmp = dest.with_name(dest.name + ".part")
        res = self._request("GET", f"/api/v1/jobs/{job_id}/result", params={"format": format}, stream=True)
        with res, open(tmp, "wb") as f:
            for chunk in res.iter_content(chunk_size=1 << 20):
                f.write(chunk)
        os.replace(tmp, dest)
        return dest

    def result(self, job_id: str, path: Union[str, os.PathLike, None] = None,
               engine: str = "h5py", frame: Union[int, str, None] = "last") -> Any:
        """Downloads the job's ``result.h5`` (:meth:`download_result`) and opens it.

        Args:
            engine: ``"h5py"``: an ``h5py.File`` (read-only; layout in docs/results.md);
                ``"xarray"``: an ``xarray.Dataset`` (:func:`demd.results.open_dataset`: the
                series, and the grains, contacts and grids of ``frame``).
            frame: for xarray: ``"last"``, ``"first"``, a frame number, or None for the series
                only.
        """
        p = self.download_result(job_id, path)
        if engine == "h5py":
            import h5py

            return h5py.File(p, "r")
        if engine == "xarray":
            from .results import open_dataset

            return open_dataset(p, frame=frame)
        raise ValueError("engine is 'h5py' or 'xarray'")

    # ---- packings ---------------------------------------------------------------------------

    def upload_packing(self, csv: Union[str, bytes, os.PathLike]) -> Dict[str, Any]:
        """``POST /api/v1/packings``: uploads a packing CSV (header ``x,y,z,r``, metres), given
        as its text or bytes or a path; returns the upload (its ``id`` goes into a job's
        ``params.packing``)."""
        if isinstance(csv, os.PathLike) or (isinstance(csv, str) and "\n" not in csv and Path(csv).is_file()):
            data = Path(csv).read_bytes()
        else:
            data = csv.encode() if isinstance(csv, str) else csv
        return self._json("POST", "/api/v1/packings", data=data, headers={"Content-Type": "text/csv"})

    def packings(self) -> List[Dict[str, Any]]:
        """``GET /api/v1/packings``: the uploads, newest first."""
        return self._json("GET", "/api/v1/packings")["packings"]

    def delete_packing(self, packing_id: str) -> None:
        """``DELETE /api/v1/packings/{id}``."""
        self._request("DELETE", f"/api/v1/packings/{packing_id}")


def _problem(res: requests.Response) -> ProblemError:
    try:
        body: Any = res.json()
    except ValueError:
        body = res.text
    return ProblemError.from_response(res.status_code, body, res.headers)


class _ProgressBar:
    """A tqdm bar (tqdm.auto: a widget in a notebook, text in a terminal) driven by events."""

    def __init__(self, job_id: Optional[str]) -> None:
        from tqdm.auto import tqdm

        self._bar = tqdm(total=1000, desc=job_id or "demd", unit="‰", leave=True,
                         bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining} {postfix}")
        self._at = 0

    def update(self, ev: Event) -> None:
        d = ev.data
        if ev.event == "progress":
            # "overall": the whole run's fraction ("progress" is the phase's)
            frac = d.get("overall", d.get("progress"))
            at = int(round(1000 * float(frac or 0)))
            if at > self._at:
                self._bar.update(at - self._at)
                self._at = at
            post = {"phase": d.get("phase")}
            if d.get("u_over_h") is not None:
                post["u/h"] = f"{d['u_over_h']:.3f}"
            if d.get("K") is not None:
                post["K"] = f"{d['K']:.3g}"
            self._bar.set_postfix(post, refresh=False)
        elif ev.event == "state":
            self._bar.set_description(f"{d.get('id', '')} {d.get('state')}", refresh=True)
            if d.get("state") == "succeeded" and self._at < 1000:
                self._bar.update(1000 - self._at)
                self._at = 1000

    def close(self) -> None:
        self._bar.close()
