#!/usr/bin/python3
"""study_executors.py [CONCURRENCY] [--settled-cache]: one study on both executors, member by member.

Submits the README's study (3 wall speeds x 4 seeds of a small earth_pressure job: 12 members)
through POST /api/v1/studies to demd --executor local (CONCURRENCY workers of one thread, default
2) and to demd --executor slurm on the one-node test cluster of tests/slurm/cluster.sh (one cpu a
job, at most CONCURRENCY at once), each an otherwise idle daemon, and waits for each study to end. Both daemons run with
--settled-cache-bytes 0 (every member settles its own packing) unless --settled-cache is given:
with the cache, a member starts from the settled packing of an earlier member of the same seed
when that one has settled by then, and its step count (which counts the settling steps of this
run) then depends on the order the members ran in, not on the executor.
Prints, per member, the varied values and K_max, K_residual and steps from each executor's
study table (GET /api/v1/studies/ID; null where the push ends before K_residual's window),
whether they and every other summary number of the table but the measured times (timing_s.*,
wall_s, particle_steps_per_s, analysis_output_fraction, settled_packing.prepared_at) are exactly
equal (the engine is
deterministic, so they must be), and each executor's wall time for the whole study, from just
before its POST to the study's end as GET /api/v1/studies/ID reports it (polled every 0.1 s).
Run from the repository root after building build/server/demd and build/server/dem; as root
(the test cluster's daemons run as root). Exits 1 when a study fails or a value differs.
"""
import os
import shutil
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "tests", "slurm"))
from demd_slurm import Demd, free_port, on_test_cluster  # noqa: E402

DEMD = os.path.join(REPO, "build", "server", "demd")
DEM = os.path.join(REPO, "build", "server", "dem")
# README.md, "A study runs the same job over a grid of values and seeds" (speeds.json)
STUDY = {"name": "wall speeds",
         "base": {"scene": "earth_pressure",
                  "params": {"d50": 0.01, "count": 150, "length": 0.15, "height": 0.1,
                             "u_over_h_end": 0.05, "settle_max_time": 1.0}},
         "grid": {"/params/wall_velocity": [0.1, 0.2, 0.4]}, "replicas": 4}
VALUES = ("K_max", "K_residual", "steps")
# the summary's measured times and rates and a clock time: they differ run to run whatever the
# executor
TIMED = ("wall_s", "particle_steps_per_s", "analysis_output_fraction",
         "settled_packing.prepared_at")


def run_study(tmp, name, args):
    """The study on a fresh demd with ARGS: (wall time [s], the study object at its end)."""
    d = Demd(DEMD, os.path.join(tmp, name), free_port(), os.path.join(tmp, name + ".log"), args)
    try:
        t0 = time.time()
        st, s = d.call("POST", "/api/v1/studies", STUDY)
        if st != 201:
            raise RuntimeError("%s: POST /api/v1/studies answered %d: %s" % (name, st, s))
        deadline = t0 + 600
        while s["state"] in ("queued", "running") and time.time() < deadline:
            time.sleep(0.1)
            s = d.call("GET", "/api/v1/studies/%s?table=false" % s["id"])[1]
        wall = time.time() - t0
        return wall, d.call("GET", "/api/v1/studies/" + s["id"])[1]
    finally:
        d.stop()


def by_member(study):
    cols = [c["name"] for c in study["table"]["columns"]]
    return {row[cols.index("member")]: dict(zip(cols, row)) for row in study["table"]["rows"]}


def main():
    args = [a for a in sys.argv[1:] if a != "--settled-cache"]
    n = int(args[0]) if args else 2
    cache = [] if "--settled-cache" in sys.argv else ["--settled-cache-bytes", "0"]
    tmp = tempfile.mkdtemp(prefix="demd_study_exec_")
    try:
        local = run_study(tmp, "local", ["--workers", str(n), "--threads-per-job", "1"] + cache)
        slurm = on_test_cluster(tmp, "study_executors", lambda: run_study(
            tmp, "slurm", ["--executor", "slurm", "--slurm-cpus", "1", "--slurm-max-jobs", str(n),
                           "--dem-bin", DEM] + cache))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    ok = True
    for name, (wall, s) in (("local", local), ("slurm", slurm)):
        if s["state"] != "succeeded":
            ok = False
            print("%s: the study ended %s: %s" % (name, s["state"], s["counts"]))
    lm, sm = by_member(local[1]), by_member(slurm[1])
    summary = [c["name"] for c in local[1]["table"]["columns"] if c["kind"] == "summary"
               and c["name"] not in TIMED and not c["name"].startswith("timing_s.")]
    print("member  v [m/s]  seed  " + "  ".join("%-26s" % ("%s local / slurm" % v) for v in VALUES)
          + "  equal")
    text = lambda x: "null" if x is None else "%.10g" % x  # noqa: E731
    others = True
    for k in sorted(lm):
        a, b = lm[k], sm.get(k, {})
        same = a.get("K_max") is not None and all(a.get(v) == b.get(v) for v in VALUES)
        diff = [c for c in summary if a.get(c) != b.get(c)]
        if diff:
            print("# member %d differs in %s" % (k, ", ".join(
                "%s %s / %s" % (c, a.get(c), b.get(c)) for c in diff)))
        others = others and not diff
        ok = ok and same
        print("%6d  %7g  %4d  " % (k, a["/params/wall_velocity"], a["/params/seed"])
              + "  ".join("%-26s" % (text(a.get(v)) + " / " + text(b.get(v))) for v in VALUES)
              + "  " + ("yes" if same else "NO"))
    ok = ok and others and len(lm) == len(sm) == 12
    print("all %d members' K_max, K_residual and steps equal on both executors: %s"
          % (len(lm), "yes" if ok else "NO"))
    print("... and every other summary number of the table but the times (%d columns): %s"
          % (len(summary), "yes" if others else "NO"))
    print("wall time of the whole study, %d members at once%s: local %.1f s, slurm %.1f s"
          % (n, ", no settled cache" if cache else "", local[0], slurm[0]))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
