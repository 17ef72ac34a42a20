"""The demd Python client against a real daemon (conftest.py starts build/server/demd): submit,
wait, results as arrays, the event stream resumed after a cut connection, cancel and retry,
422s whose every problem the client finds first with the daemon's messages, problem errors."""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import demd
from conftest import ROOT, CuttingProxy, Daemon

# tiny jobs on one thread: a box_settle of 60 grains that ends in a fraction of a second; an
# earth_pressure of 150 grains pushed to u/h = 0.05 (about 1 s here) with three frames and their
# grids; a box_settle that streams 15 or so events over about 2 s; one that would run for hours
TINY = {"scene": "box_settle", "params": {"count": 60, "box": [0.02, 0.04, 0.02], "duration": 0.01}}
SMALL_EP = {"scene": "earth_pressure",
            "params": {"d50": 0.01, "count": 150, "length": 0.15, "height": 0.1, "wall_velocity": 0.2,
                       "u_over_h_end": 0.05, "settle_max_time": 1.0},
            "output": {"frames_at": [0.02], "frame_every": 0.02}}
STREAMING = {"scene": "box_settle", "params": {"count": 60, "box": [0.02, 0.04, 0.02], "duration": 0.2}}
SLOW = {"scene": "box_settle", "params": {"count": 60, "box": [0.02, 0.04, 0.02], "duration": 100}}


@pytest.fixture(scope="module")
def client(daemon: Daemon) -> demd.Client:
    return demd.Client(daemon.url)


@pytest.fixture(scope="module")
def done(client: demd.Client) -> str:
    """The id of a SMALL_EP job that has succeeded."""
    job = client.submit(SMALL_EP)
    rec = client.wait(job["id"], progress=True, timeout=300, check=True)
    assert rec["state"] == "succeeded"
    return job["id"]


def test_submit_returns_the_normalised_job(client: demd.Client) -> None:
    rec = client.submit(TINY, priority=3, idempotency_key="py-1")
    assert rec["state"] in ("queued", "running", "succeeded")
    assert rec["priority"] == 3
    assert rec["job"]["params"]["count"] == 60
    assert rec["job"]["params"]["r_min"] == client.default_job("box_settle")["params"]["r_min"]
    again = client.submit(TINY, priority=3, idempotency_key="py-1")
    assert again["id"] == rec["id"]  # the same key and body: the same job
    with pytest.raises(demd.Conflict) as e:
        client.submit(SLOW, idempotency_key="py-1")
    assert e.value.type == "urn:demd:problem:idempotency-key-reused"
    other = client.submit(TINY)  # (without the key: a second job)
    assert rec["id"] in [j["id"] for j in client.jobs()]
    assert len(client.jobs(limit=1)) == 1
    everything = [j["id"] for j in client.request("GET", "/api/v1/jobs", params={"limit": 500})["jobs"]]
    saved, demd.client.PAGE_SIZE = demd.client.PAGE_SIZE, 1  # one job a page: the cursors followed
    try:
        assert [j["id"] for j in client.jobs()] == everything and len(everything) >= 2
        assert [j["id"] for j in client.jobs(limit=2)] == everything[:2]
    finally:
        demd.client.PAGE_SIZE = saved
    assert client.request("GET", "/api/v1/jobs", params={"limit": 1})["jobs"][0]["id"] == client.jobs(limit=1)[0]["id"]
    assert client.request("GET", "/api/v1/metrics").startswith("# HELP")
    assert client.job(rec["id"])["id"] == rec["id"]
    client.wait(rec["id"], timeout=300, check=True)
    client.wait(other["id"], timeout=300, check=True)


def test_a_name_and_tags_are_kept_and_filter_the_list(client: demd.Client) -> None:
    a = client.submit({**TINY, "tags": ["sweep"]}, name="Loose sand, run A", tags=["d50:5mm"])
    b = client.submit(TINY, name="dense B", tags=["sweep", "dense"])
    assert a["name"] == "Loose sand, run A" and a["tags"] == ["sweep", "d50:5mm"]
    assert a["job"]["tags"] == a["tags"] and client.job(a["id"])["name"] == a["name"]
    assert [j["id"] for j in client.jobs(tag="d50:5mm")] == [a["id"]]
    assert {j["id"] for j in client.jobs(tag="sweep")} >= {a["id"], b["id"]}
    assert [j["id"] for j in client.jobs(search="LOOSE")] == [a["id"]]      # without case
    assert [j["id"] for j in client.jobs(search="dens")] == [b["id"]]       # a name or a tag
    assert [j["id"] for j in client.jobs(search=b["id"][:9])] == [b["id"]]  # the id
    assert [j["id"] for j in client.jobs(tag="sweep", search="dense")] == [b["id"]]
    assert client.jobs(tag="nope") == []
    client.wait(a["id"], timeout=300, check=True)
    client.wait(b["id"], timeout=300, check=True)


def test_series_fields_and_result_file_agree(client: demd.Client, done: str, tmp_path: Path) -> None:
    df = client.series(done)
    assert len(df) > 10
    for col in ("u_over_h", "K", "contacts", "kinetic_energy", "time", "step"):
        assert col in df.columns
    assert df.attrs["units"]["time"] == "s"
    assert df["u_over_h"].iloc[-1] == pytest.approx(0.05, abs=1e-3) and df["K"].max() > 0
    assert (np.diff(df["time"].to_numpy()) > 0).all()
    frames = client.frames(done)
    assert len(frames) == 3
    last = frames[-1]["frame"]

    rot = client.field(done, "rotation")
    assert rot.frame == last and rot.units == "deg"
    assert rot.values.shape == rot.counts.shape == (len(rot.y), len(rot.x))
    assert np.all(np.isnan(rot.values) == (rot.counts == 0))
    grains = client.field(done, "particles", frame=0)
    assert grains["frame"] == 0 and 100 < len(grains["x"]) <= 150  # trimmed to the wall height
    assert np.all(grains["r"] >= 0.0025 - 1e-12) and np.all(grains["r"] <= 0.0075 + 1e-12)
    contacts = client.field(done, "contacts")
    assert contacts["i"].dtype == np.int64 and contacts["fn"].shape == contacts["i"].shape

    with client.result(done, path=tmp_path / "r.h5") as f:
        np.testing.assert_array_equal(f["series/time"][()], df["time"].to_numpy())
        assert json.loads(f["job"][()].decode())["params"]["count"] == 150
    ds = client.result(done, path=tmp_path / "r2.h5", engine="xarray")
    np.testing.assert_array_equal(ds["time"].values, df["time"].to_numpy())
    assert ds["time"].attrs["units"] == "s"
    assert ds.attrs["frame"] == last
    last_grains = client.field(done, "particles")
    np.testing.assert_allclose(ds["x"].values, last_grains["x"], rtol=1e-15, atol=0)
    np.testing.assert_allclose(ds["rotation"].values, rot.values, rtol=1e-15, equal_nan=True)
    np.testing.assert_allclose(ds["x_rotation"].values, rot.x, rtol=1e-15)
    assert ds.attrs["n_grains"] == len(last_grains["x"]) and demd.results.summary_of(ds)["steps"] > 0
    xdmf = client.download_result(done, tmp_path / "r.xdmf", format="xdmf")
    assert b"Xdmf" in xdmf.read_bytes()


def test_the_summary_averages_K_max_as_the_benchmark_does(client: demd.Client, done: str) -> None:
    # K_error judges the summary's K_max_averaged (api::averaged_peak, C++) against tables that
    # bench/accuracy/sweep.py's averaged_peak measured: the two must agree on the job's own series
    pytest.importorskip("matplotlib")  # (sweep.py draws its figures with it)
    sys.path.insert(0, str(ROOT / "bench" / "accuracy"))
    import sweep  # noqa: E402  (bench/accuracy/sweep.py)

    summary = client.job(done)["summary"]
    df = client.series(done)
    k, at = sweep.averaged_peak(df["u_over_h"].to_numpy(), df["K"].to_numpy(), 0.005)
    assert np.isfinite(k) and k > 0
    assert summary["K_max_averaged"] == pytest.approx(k, rel=1e-12)
    assert summary["u_over_h_at_K_max_averaged"] == pytest.approx(at, rel=1e-12)
    # and the window is the benchmark's: a wider one gives another value
    assert summary["K_max_averaged"] != pytest.approx(
        sweep.averaged_peak(df["u_over_h"].to_numpy(), df["K"].to_numpy(), 0.02)[0], rel=1e-9)


def test_watch_resumes_after_a_cut_connection_without_losing_or_repeating(
        client: demd.Client, daemon: Daemon) -> None:
    proxy = CuttingProxy(daemon.port, cut_after=3)
    try:
        job = client.submit(STREAMING)
        through = demd.Client(proxy.url)
        got = list(through.watch(job["id"], reconnect_delay=0.05))
    finally:
        proxy.close()
    assert proxy.cuts == 1
    assert got[-1].terminal and got[-1].data["state"] == "succeeded"
    ids = [int(e.id) for e in got if e.id is not None]
    assert len(ids) == len(set(ids)), "an event came twice"
    assert ids == sorted(ids)
    # the client came back with the id of the last event it had received before the cut
    resumed = [r for r in proxy.requests if b"Last-Event-ID:" in r]
    assert resumed, "the second request carried no Last-Event-ID"
    sent = int(resumed[0].split(b"Last-Event-ID: ")[1].split(b"\r\n")[0])
    assert sent in ids and ids.index(sent) >= 2  # after the third event (a partial 4th dropped)
    assert len(ids) > ids.index(sent) + 1, "no event came after the cut"
    # the daemon's whole record of the job's events (its stream replayed from the start)
    full = [int(e.id) for e in client.watch(job["id"]) if e.id is not None]
    assert ids == full


def test_cancel_and_retry(client: demd.Client) -> None:
    job = client.submit(SLOW)
    deadline = time.monotonic() + 30
    while client.job(job["id"])["state"] != "running":
        assert time.monotonic() < deadline
        time.sleep(0.02)
    t0 = time.monotonic()
    with pytest.raises(TimeoutError):
        client.wait(job["id"], timeout=0.5)
    assert time.monotonic() - t0 < 5
    rec = client.cancel(job["id"])
    assert rec["state"] == "cancelled"
    with pytest.raises(demd.Conflict) as e:
        client.cancel(job["id"])
    assert e.value.status == 409 and e.value.type == "urn:demd:problem:job-terminal"
    assert "already cancelled" in e.value.detail
    with pytest.raises(demd.NotFound):
        client.download_result(job["id"])
    again = client.retry(job["id"])
    assert again["state"] in ("queued", "running") and again["attempts"] == 2
    assert client.cancel(again["id"])["state"] == "cancelled"
    with pytest.raises(demd.JobFailed) as f:
        client.wait(job["id"], check=True)
    assert f.value.job["state"] == "cancelled"


BAD_JOBS = [
    # field checks: type, range, integer, choices, unknown members, non-objects, arrays
    {"scene": "earth_pressure", "zzz": 1,
     "params": {"d50": -1, "bogus": 2, "count": 1.5, "mode": "sideways", "seed": "one",
                "material": {"E_c": "hard", "nu_c": 0, "x~/y": 1}},
     "numerics": {"threads": -1, "rolling": "yes", "preset": 3},
     "output": {"frames_at": [0.1, -2, "x"], "window": 0.5}},
    {"scene": "box_settle", "params": 5, "output": {"frames_at": 0.1}},
    {"scene": "box_settle", "params": {"material": [1]}, "numerics": {"dt": 2}},
    {"scene": "earth_pressure", "params": {"packing": "x" * 5000}},
    {"scene": "triaxial", "params": {"sigma_3": -1, "height": 0.2, "servo_gain": 2}},
    {"scene": "biaxial", "params": {"axial_strain_end": 0.9, "material": {"friction_deg": 95}}},
    {"scene": "triaxial", "numerics": {"dt": 1e-3}},
    # checks across fields (run once every field is valid)
    {"scene": "box_settle", "params": {"r_min": 0.002, "r_max": 0.001}},
    {"scene": "box_settle", "params": {"box": [0.001, 0.1, 0.05], "r_max": 0.002, "r_min": 0.001}},
    {"scene": "box_settle", "params": {"box": [0.1, 0.1]}},
    {"scene": "earth_pressure", "params": {"preset": "d50_2mm", "height": 0.015, "length": 0.01}},
    {"scene": "earth_pressure", "numerics": {"dt": 1e-4, "preset": "fast"}},
    {"scene": "box_settle", "numerics": {"dt": 1e-5, "mass_scaling": 2}},
    {"scene": "triaxial", "numerics": {"contact_damping": 0.3}},
    {"scene": "earth_pressure", "params": {"layer": "walls"}, "numerics": {"preset": "accurate"}},
    # a job's name and tags
    {"scene": "box_settle", "name": "x" * 121, "tags": "one"},
    {"scene": "box_settle", "name": 5, "tags": ["ok", "", "sp ace", "ok", "x" * 41, 3, "é"]},
    {"scene": "box_settle", "name": "line\nbreak", "tags": ["t"] * 17},
    # the whole job
    {"params": {}}, {"scene": 3}, {"scene": "nope"}, [1, 2],
    {"scene": "box_settle", "priority": 2000}, {"scene": "box_settle", "priority": 1.0},
]


@pytest.mark.parametrize("bad", BAD_JOBS, ids=range(len(BAD_JOBS)))
def test_invalid_job_names_every_problem_as_the_daemon_does(client: demd.Client, bad: object) -> None:
    with pytest.raises(demd.InvalidJob) as local:
        client.submit(bad)  # type: ignore[arg-type]
    assert local.value.local
    with pytest.raises(demd.InvalidJob) as remote:
        client.submit(bad, validate=False)  # type: ignore[arg-type]
    assert not remote.value.local
    assert local.value.problem == remote.value.problem
    assert remote.value.errors, "a 422 without its problems"


def test_the_first_bad_job_lists_each_problem(client: demd.Client) -> None:
    errs = client.validate(BAD_JOBS[0])  # type: ignore[arg-type]
    where = [e["pointer"] for e in errs]
    for p in ("/zzz", "/params/bogus", "/params/material/x~0~1y", "/params/d50", "/params/count",
              "/params/mode", "/params/seed", "/params/material/E_c", "/params/material/nu_c",
              "/numerics/threads", "/numerics/rolling", "/numerics/preset", "/output/frames_at/1",
              "/output/frames_at/2", "/output/window"):
        assert p in where, p
    assert len(errs) == 15
    assert {"pointer": "/params/d50", "message": "must be in [0.0001, 0.05] m"} in errs
    assert client.validate(TINY) == [] and client.validate(client.default_job("earth_pressure")) == []


def test_limits_are_the_daemons(tmp_path: Path) -> None:
    d = Daemon(tmp_path, "--max-particles", "100")
    try:
        c = demd.Client(d.url)
        big = {"scene": "box_settle", "params": {"count": 500}}
        assert c.validate(big) == []  # valid: only the daemon knows its limits
        with pytest.raises(demd.InvalidJob) as e:
            c.submit(big)
        assert e.value.type == "urn:demd:problem:limits-exceeded" and not e.value.local
        assert e.value.errors == [{"pointer": "/params/count",
                                   "message": "exceeds this server's limit of 100 grains"}]
    finally:
        d.stop()


def test_errors_carry_the_problem(client: demd.Client) -> None:
    with pytest.raises(demd.NotFound) as e:
        client.job("0123456789abcdef")
    assert (e.value.status, e.value.type, e.value.title) == (404, "about:blank", "Not Found")
    assert "0123456789abcdef" in e.value.detail
    with pytest.raises(demd.BadRequest) as b:
        client.jobs(state="bogus")
    assert b.value.errors == [{"parameter": "state",
                               "message": "one of queued, running, succeeded, failed, cancelled"}]
    assert "state: one of" in str(b.value)


def test_a_token(tmp_path: Path) -> None:
    (tmp_path / "token").write_text("sesame\n")
    d = Daemon(tmp_path, "--token-file", str(tmp_path / "token"))
    try:
        with pytest.raises(demd.Unauthorized) as e:
            demd.Client(d.url, token="").health()
        assert e.value.type == "urn:demd:problem:unauthorized"
        assert e.value.headers.get("WWW-Authenticate", "").startswith("Bearer")
        assert demd.Client(d.url, token="sesame").health()["status"] == "ok"
    finally:
        d.stop()


def test_packings(client: demd.Client) -> None:
    up = client.upload_packing("x,y,z,r\n0.01,0.01,0,0.002\n0.03,0.01,0,0.002\n")
    assert up["id"].startswith("upload:") and up["grains"] == 2
    assert up["id"] in [p["id"] for p in client.packings()]
    client.delete_packing(up["id"])
    with pytest.raises(demd.InvalidJob) as e:
        client.upload_packing("x,y\n1,2\n")
    assert e.value.type == "urn:demd:problem:invalid-packing"


def test_normalising_here_gives_the_daemons_job(client: demd.Client, done: str) -> None:
    cat = client.scenes()
    assert demd.normalize_job(SMALL_EP, cat) == client.job(done)["job"]
    for s in cat["scenes"]:
        assert demd.normalize_job({"scene": s["name"]}, cat) == s["defaults"]
    fast = demd.normalize_job({"scene": "earth_pressure", "numerics": {"preset": "fast"}}, cat)
    assert fast["params"]["wall_velocity"] == cat["scenes"][0]["accuracy_presets"]["fast"]["wall_velocity"]


def test_the_worked_example_plots_a_job(daemon: Daemon, done: str, tmp_path: Path) -> None:
    # python/examples/seed_fast.py --job: the plotting half of the example, on the small job
    r = subprocess.run([sys.executable, str(ROOT / "python" / "examples" / "seed_fast.py"), "--url", daemon.url,
                        "--job", done, "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("K_max ")
    for name in ("seed_fast_K_vs_u_over_h.png", "seed_fast_rotation_last_frame.png"):
        assert (tmp_path / name).stat().st_size > 10000
