#!/usr/bin/python3
"""slurm_executor_test.py DEMD DEM: demd --executor slurm against a real one-node Slurm cluster.

Starts the cluster (tests/slurm/cluster.sh) in a temporary folder and demd on a free loopback
port with the Slurm executor, and submits one study (POST /api/v1/studies) of four small
earth_pressure members: two wall speeds x two seeds, with a slurm block in its base. Follows a
member's progress events over SSE and the study's counts and members' states
(GET /api/v1/studies/ID), kills demd with SIGKILL while the members run and restarts it, cancels
one member (DELETE /api/v1/jobs/ID) through the restarted demd: the study shows it (and a study
event says so), the others are re-attached (the same Slurm job ids, no second sbatch) and end
succeeded, the study ends cancelled, and table.csv gives each succeeded member the K_max (and the
job its step count) of the member's own job run here by `dem run` (the engine is deterministic).
Then, with single jobs: a job cancelled with scancel by hand fails saying so, a run that fails on
the node fails with Slurm's state and the run's message, a partition sbatch refuses fails with
sbatch's reason, a job from an earlier job's packing runs, a job outlives a stop of demd
(SIGTERM) and is re-attached, and a bad "slurm" block gets 422, in a job and in a study's base.
Fails, saying why, when Slurm is not installed or the cluster does not start.
Prints one line per check; exits 1 on any failure.
"""
import csv
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

from demd_slurm import Demd, Events, cluster, free_port, job_body

DEMD, DEM = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
failures = []


def check(desc, ok, detail=""):
    print(("ok - " if ok else "not ok - ") + desc + ("" if ok or not detail else ": " + str(detail)),
          flush=True)
    if not ok:
        failures.append(desc)
    return ok


def slurm_args(bin_dir):
    return ["--executor", "slurm", "--slurm-bin-dir", bin_dir, "--slurm-cpus", "1",
            "--slurm-max-jobs", "4", "--dem-bin", DEM]


def squeue_state(env, sid):
    r = subprocess.run(["squeue", "-h", "-t", "all", "-j", str(sid), "-o", "%T"], env=env,
                       capture_output=True, text=True)
    return r.stdout.strip()


def main():
    tmp = tempfile.mkdtemp(prefix="demd_slurm_")
    cluster_dir = os.path.join(tmp, "cluster")
    os.makedirs(cluster_dir)
    rc, err = cluster("start", cluster_dir)
    if rc != 0:
        print(err, end="")
        check("the Slurm test cluster starts (tests/slurm/cluster.sh)", False,
              err.strip().splitlines()[-1] if err.strip() else "")
        return
    check("the Slurm test cluster starts", True)
    env = dict(os.environ, SLURM_CONF=os.path.join(cluster_dir, "slurm.conf"))
    os.environ["SLURM_CONF"] = env["SLURM_CONF"]
    daemons = []
    try:
        run(tmp, env, daemons)
    finally:
        for d in daemons:
            d.stop()
        # no job of the test outlives it: cancel what is left, then stop the daemons
        left = subprocess.run(["squeue", "-h", "-o", "%i"], env=env, capture_output=True,
                              text=True).stdout.split()
        if left:
            subprocess.run(["scancel"] + left, env=env)
            deadline = time.time() + 15
            while time.time() < deadline and subprocess.run(
                    ["squeue", "-h", "-o", "%i"], env=env, capture_output=True,
                    text=True).stdout.strip():
                time.sleep(0.2)
        cluster("stop", cluster_dir)
        if not failures:
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            print("# kept for inspection: " + tmp)


def run(tmp, env, daemons):
    data = os.path.join(tmp, "data")
    log = os.path.join(tmp, "demd.log")
    # sbatch, squeue and scancel through a folder of our own, whose sbatch logs each call
    bins = os.path.join(tmp, "bin")
    os.makedirs(bins)
    sbatch_log = os.path.join(tmp, "sbatch.log")
    real = {c: shutil.which(c) for c in ("sbatch", "squeue", "scancel")}
    with open(os.path.join(bins, "sbatch"), "w") as f:
        f.write('#!/bin/sh\necho "$@" >> %s\nexec %s "$@"\n' % (sbatch_log, real["sbatch"]))
    os.chmod(os.path.join(bins, "sbatch"), 0o755)
    for c in ("squeue", "scancel"):
        os.symlink(real[c], os.path.join(bins, c))

    port = free_port()
    d = Demd(DEMD, data, port, log, slurm_args(bins))
    daemons.append(d)
    st, body = d.call("POST", "/api/v1/jobs", dict(job_body(1), slurm={"cpus": 0, "queue": "x"}))
    check("a bad slurm block gets 422 naming each field",
          st == 422 and {e["pointer"] for e in body.get("errors", [])} == {"/slurm/cpus", "/slurm/queue"},
          body)

    st, body = d.call("POST", "/api/v1/studies", {"base": dict(job_body(1), slurm={"cpus": 0}),
                                                  "grid": {"/params/wall_velocity": [0.1, 0.2]}})
    check("a study whose base has a bad slurm block gets 422 naming it in each member",
          st == 422 and [(e.get("member"), e["pointer"]) for e in body.get("errors", [])]
          == [(0, "/slurm/cpus"), (1, "/slurm/cpus")], body)

    # one study of four members: two wall speeds x two seeds; the slow ones run ~2x longer
    base = job_body(1)
    del base["params"]["seed"]
    base["slurm"] = {"time_limit_s": 61}  # Slurm's whole minutes: 2 min
    spec = {"name": "slurm study", "base": base,
            "grid": {"/params/wall_velocity": [0.002, 0.001]}, "replicas": 2}
    ev_all = Events(port)
    time.sleep(0.2)  # the stream is open before the POST
    t_submit = time.time()
    st, study = d.call("POST", "/api/v1/studies", spec)
    if not check("the study is accepted (201)", st == 201, study):
        return
    sid_ = study["id"]
    ids = [m["job_id"] for m in sorted(study["members"], key=lambda m: m["index"])]
    check("... with its four members in order (speed, then seed)",
          [(m["varied"]["/params/wall_velocity"], m["varied"]["/params/seed"])
           for m in sorted(study["members"], key=lambda m: m["index"])]
          == [(0.002, 1), (0.002, 2), (0.001, 1), (0.001, 2)], study["members"])
    a, b_, c, x = ids  # x: a slow one, to cancel
    ev = Events(port, a)

    first = ev.first("progress", 30)
    check("a progress event of a member run in Slurm arrives over SSE", first is not None)
    if first:
        print("# study submission to the first member's first progress event: %.2f s"
              % (first[0] - t_submit))
        check("... with the local job's fields", all(k in first[2] for k in
                                                      ("phase", "progress", "step", "eta_s")), first[2])
    recs = {j: d.wait(j, lambda r: r["state"] == "running" and r.get("executor"), 20) for j in ids}
    sids = {j: (recs[j].get("executor") or {}).get("slurm_job_id") for j in ids}
    check("each member records its Slurm job id",
          all(isinstance(s, int) and s > 0 for s in sids.values()), sids)
    check("the study's time limit reaches each member's sbatch, rounded up to whole minutes",
          all("--time=0-00:02:00" in open(os.path.join(data, "jobs", j, "slurm.sh")).read()
              for j in ids) and recs[a]["executor"].get("time_limit_s") == 120,
          recs[a].get("executor"))
    st, s_run = d.call("GET", "/api/v1/studies/" + sid_)
    check("GET /studies/ID: the study runs, its counts say four running",
          st == 200 and s_run["state"] == "running"
          and s_run["counts"]["running"] == 4 and s_run["counts"]["total"] == 4,
          (st, s_run.get("state"), s_run.get("counts")))
    check("... and each member's state is running",
          [m["state"] for m in s_run.get("members", [])] == ["running"] * 4,
          [m["state"] for m in s_run.get("members", [])])

    # kill -9 demd while the members run; they go on in Slurm
    check("the members run when demd is killed",
          all(d.job(j)["state"] == "running" for j in ids), [d.job(j)["state"] for j in ids])
    d.kill9()
    daemons.remove(d)
    check("their Slurm jobs keep running without demd",
          all(squeue_state(env, sids[j]) in ("RUNNING", "COMPLETED") for j in ids),
          [squeue_state(env, sids[j]) for j in ids])

    # meanwhile the succeeded-to-be members here, with dem run: each member's own job
    local = {}
    procs = []
    for k, j in enumerate((a, b_, c)):
        job = dict(recs[j]["job"])
        job.pop("slurm", None)
        out = os.path.join(tmp, "local%d" % k)
        path = os.path.join(tmp, "member%d.json" % k)
        with open(path, "w") as f:
            json.dump(job, f)
        procs.append((j, subprocess.Popen([DEM, "run", path, "--out", out, "--threads", "1",
                                           "--no-cache", "--quiet"], stdout=subprocess.PIPE,
                                          text=True)))

    d = Demd(DEMD, data, port, log, slurm_args(bins))
    daemons.append(d)
    ev2 = [Events(port, j) for j in (a, b_, c)]
    ev_all = Events(port)
    time.sleep(0.2)

    # cancel one member through the restarted demd: scancel, and the member ends cancelled
    st, _ = d.call("DELETE", "/api/v1/jobs/" + x)
    rx = d.wait(x, lambda r: r["state"] not in ("queued", "running"), 20)
    check("a re-attached member cancelled through demd ends cancelled", rx["state"] == "cancelled", rx)
    check("... and its Slurm job was cancelled", squeue_state(env, sids[x]) == "CANCELLED",
          squeue_state(env, sids[x]))
    ckpt = os.path.join(data, "jobs", x, "checkpoint.bin")
    deadline = time.time() + 10
    while not os.path.exists(ckpt) and time.time() < deadline:
        time.sleep(0.1)
    check("... the run stopped on its SIGTERM, keeping a checkpoint", os.path.exists(ckpt))
    st, s_c = d.call("GET", "/api/v1/studies/%s?table=false" % sid_)
    check("the study shows the cancelled member and goes on running",
          s_c["state"] == "running" and s_c["counts"]["cancelled"] == 1
          and [m["state"] for m in s_c["members"]][3] == "cancelled",
          (s_c.get("state"), s_c.get("counts")))
    e = ev_all.first("study", 5)
    deadline = time.time() + 5
    while time.time() < deadline and not any(
            ev_[1] == "study" and ev_[2].get("member") == x
            and ev_[2].get("member_state") == "cancelled" for ev_ in ev_all.events):
        time.sleep(0.05)
    check("... and a study event says so on the event stream",
          any(ev_[1] == "study" and ev_[2].get("study_id") == sid_ and ev_[2].get("member") == x
              and ev_[2].get("member_state") == "cancelled"
              and ev_[2].get("counts", {}).get("cancelled") == 1 for ev_ in ev_all.events),
          [ev_[2] for ev_ in ev_all.events if ev_[1] == "study"] or e)

    done = {j: d.wait(j, lambda r: r["state"] not in ("queued", "running"), 60) for j in (a, b_, c)}
    for j, p in procs:
        out, _ = p.communicate(timeout=60)
        local[j] = json.loads(out.strip().splitlines()[-1])
    check("after the restart the three other members end succeeded",
          all(done[j]["state"] == "succeeded" for j in done),
          {j: (done[j]["state"], done[j]["error"]) for j in done})
    check("... re-attached to the same Slurm jobs",
          all((done[j].get("executor") or {}).get("slurm_job_id") == sids[j] for j in done),
          {j: done[j].get("executor") for j in done})
    with open(sbatch_log) as f:
        n_sbatch = sum(1 for line in f if line.startswith("--parsable"))
    check("... with no second sbatch (one submission a member)", n_sbatch == 4, n_sbatch)
    time.sleep(0.3)  # the streams' last events
    check("the restarted demd streams the re-attached members' progress",
          any(e[1] == "progress" for s in ev2 for e in s.events), [len(s.events) for s in ev2])
    check("... and their end",
          all(any(e[1] == "state" and e[2].get("state") == "succeeded" for e in s.events)
              for s in ev2), [[e[1] for e in s.events] for s in ev2])
    st, s_end = d.call("GET", "/api/v1/studies/%s?table=false" % sid_)
    check("the study ends cancelled (three succeeded, one cancelled; docs/api.md)",
          s_end["state"] == "cancelled" and s_end["counts"]["succeeded"] == 3
          and s_end["counts"]["cancelled"] == 1 and s_end["counts"]["running"] == 0,
          (s_end.get("state"), s_end.get("counts")))
    st, csv_text = d.call("GET", "/api/v1/studies/%s/table.csv" % sid_)
    rows = list(csv.DictReader(io.StringIO(csv_text.decode() if st == 200 else "")))
    check("table.csv is served, one row a member", st == 200 and len(rows) == 4, (st, csv_text[:200]))
    by_job = {r["job_id"]: r for r in rows}
    for k, j in enumerate((a, b_, c)):
        r = by_job.get(j, {})
        kcsv = float(r["K_max [-]"]) if r.get("K_max [-]") else None
        check("member %d's K_max in table.csv is that of dem run here" % k,
              kcsv == local[j].get("K_max") and r.get("state") == "succeeded",
              (kcsv, local[j].get("K_max")))
        s = done[j].get("summary") or {}
        check("... and so are its job's K_max and steps",
              s.get("K_max") == local[j].get("K_max") and s.get("steps") == local[j].get("steps"),
              (s.get("K_max"), local[j].get("K_max"), s.get("steps"), local[j].get("steps")))
    check("the cancelled member's row has no K_max", by_job.get(x, {}).get("K_max [-]") == "",
          by_job.get(x))
    st, h5 = d.call("GET", "/api/v1/jobs/%s/result" % a)
    check("the result file is served", st == 200 and h5[:8] == b"\x89HDF\r\n\x1a\n", st)
    st, frames = d.call("GET", "/api/v1/jobs/%s/frames" % a)
    check("its frames are served", st == 200 and len(frames) >= 2, frames)

    # a job cancelled with scancel by hand fails, saying so
    st, rec = d.call("POST", "/api/v1/jobs", job_body(5))
    r5 = d.wait(rec["id"], lambda r: r["state"] == "running" and r.get("executor"), 20)
    sid5 = (r5.get("executor") or {}).get("slurm_job_id")
    subprocess.run(["scancel", str(sid5)], env=env)
    r5 = d.wait(rec["id"], lambda r: r["state"] not in ("queued", "running"), 20)
    check("a job cancelled outside demd fails, saying so",
          r5["state"] == "failed" and "cancelled outside demd" in (r5["error"] or ""), r5)

    # a run that fails on the node fails the job with Slurm's state and the run's message
    b = job_body(6)
    b["numerics"] = {"max_overlap_ratio": 1e-9}  # the stability guard stops it at once
    st, rec = d.call("POST", "/api/v1/jobs", b)
    r6 = d.wait(rec["id"], lambda r: r["state"] not in ("queued", "running"), 30)
    check("a run that fails in Slurm fails the job with Slurm's state and the run's message",
          r6["state"] == "failed" and "ended FAILED (exit code 1:0" in (r6["error"] or "")
          and "unstable at step" in (r6["error"] or ""), r6["error"])
    # a job sbatch refuses fails with sbatch's reason
    st, rec = d.call("POST", "/api/v1/jobs", dict(job_body(7), slurm={"partition": "nope"}))
    r7 = d.wait(rec["id"], lambda r: r["state"] not in ("queued", "running"), 20)
    check("a job sbatch refuses fails with sbatch's reason",
          r7["state"] == "failed" and "sbatch refused the job" in (r7["error"] or "")
          and "partition" in (r7["error"] or ""), r7["error"])
    # a job from an earlier job's settled packing reads it on the node as demd would
    b = job_body(8)
    b["params"].update(packing="job:" + a, wall_velocity=0.2, u_over_h_end=0.01)
    st, rec = d.call("POST", "/api/v1/jobs", b)
    r8 = d.wait(rec["id"], lambda r: r["state"] not in ("queued", "running"), 30)
    check("a job from an earlier job's packing (job:ID) runs in Slurm", r8["state"] == "succeeded",
          r8["error"])

    # a stop of demd (SIGTERM) leaves the Slurm job running; the next start re-attaches
    st, rec = d.call("POST", "/api/v1/jobs", job_body(9))
    r9 = d.wait(rec["id"], lambda r: r["state"] == "running" and r.get("executor"), 20)
    sid9 = (r9.get("executor") or {}).get("slurm_job_id")
    deadline = time.time() + 15
    while squeue_state(env, sid9) == "PENDING" and time.time() < deadline:
        time.sleep(0.1)
    d.stop()
    daemons.remove(d)
    check("demd's SIGTERM leaves the running Slurm job running",
          squeue_state(env, sid9) == "RUNNING",
          squeue_state(env, sid9))
    d = Demd(DEMD, data, port, log, slurm_args(bins))
    daemons.append(d)
    r9 = d.wait(rec["id"], lambda r: r["state"] not in ("queued", "running"), 60)
    check("... and the next start re-attaches to it until it succeeds",
          r9["state"] == "succeeded" and r9["executor"]["slurm_job_id"] == sid9, r9["error"])
    with open(sbatch_log) as f:
        n_sbatch = sum(1 for line in f if line.startswith("--parsable"))
    check("... without a second sbatch", n_sbatch == 9, n_sbatch)


if __name__ == "__main__":
    t0 = time.time()
    try:
        main()
    except Exception as e:  # a broken step fails the test with its message
        check("the test ran to its end", False, repr(e))
    print("# %.1f s" % (time.time() - t0))
    print("%d failed" % len(failures))
    sys.exit(1 if failures else 0)
