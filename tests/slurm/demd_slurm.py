"""demd_slurm.py: helpers of the Slurm executor's test and benchmark (tests/slurm/
slurm_executor_test.py, bench/slurm_overhead.py): a demd process, an event stream, a small
earth_pressure job, the one-node test cluster (and a call on it). Threads: Events reads its stream on a thread of its
own; the rest runs on the caller's."""
import http.client
import json
import os
import signal
import socket
import subprocess
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Demd:
    """One demd process serving DATA on PORT with ARGS, its stderr in LOG."""

    def __init__(self, demd, data, port, log, args):
        self.port = port
        self.log = open(log, "ab")
        self.proc = subprocess.Popen(
            [demd, "--data", data, "--listen", "127.0.0.1:%d" % port] + args,
            stdout=self.log, stderr=self.log)
        deadline = time.time() + 15
        while time.time() < deadline:
            try:
                if self.call("GET", "/api/v1/health")[0] == 200:
                    return
            except OSError:
                pass
            if self.proc.poll() is not None:
                raise RuntimeError("demd exited with %d (see %s)" % (self.proc.returncode, log))
            time.sleep(0.05)
        raise RuntimeError("demd did not answer within 15 s")

    def call(self, method, path, body=None):
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=10)
        c.request(method, path, body=None if body is None else json.dumps(body),
                  headers={"Content-Type": "application/json"})
        r = c.getresponse()
        data = r.read()
        c.close()
        ctype = r.getheader("Content-Type", "")
        return r.status, (json.loads(data) if "json" in ctype and data else data)

    def job(self, jid):
        return self.call("GET", "/api/v1/jobs/" + jid)[1]

    def wait(self, jid, pred, timeout):
        deadline = time.time() + timeout
        j = self.job(jid)
        while not pred(j) and time.time() < deadline:
            time.sleep(0.1)
            j = self.job(jid)
        return j

    def kill9(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


class Events(threading.Thread):
    """The SSE stream of one job, as (time, event, data) in self.events."""

    def __init__(self, port, jid=None):
        super().__init__(daemon=True)
        self.port, self.jid, self.events = port, jid, []
        self.opened = time.time()
        self.start()

    def run(self):
        try:
            c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
            c.request("GET", "/api/v1/jobs/%s/events" % self.jid if self.jid else "/api/v1/events")
            r = c.getresponse()
            event, data = "", ""
            while True:
                line = r.fp.readline()
                if not line:
                    return
                line = line.decode().rstrip("\n")
                if line.startswith("event:"):
                    event = line[6:].strip()
                elif line.startswith("data:"):
                    data += line[5:].strip()
                elif line == "":
                    if event:
                        self.events.append((time.time(), event, json.loads(data) if data else None))
                    event, data = "", ""
        except (OSError, ValueError, http.client.HTTPException):
            return

    def first(self, name, timeout, job=None):
        """The first event NAME (of JOB's, on the stream of every job), waiting up to TIMEOUT."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            for e in self.events:
                if e[1] == name and (job is None or (e[2] or {}).get("job_id") == job):
                    return e
            time.sleep(0.05)
        return None


def job_body(seed):
    # ~4 s on one core: 150 grains of d50 = 1 cm pushed slowly to u/h = 0.03
    return {"scene": "earth_pressure",
            "params": {"d50": 0.01, "count": 150, "length": 0.15, "height": 0.1,
                       "wall_velocity": 0.002, "u_over_h_end": 0.03, "settle_max_time": 1.0,
                       "seed": seed},
            "output": {"frames_at": [0.01, 0.03], "frame_every": 0.0, "series_every": 0.001}}




def cluster(cmd, folder):
    """tests/slurm/cluster.sh CMD FOLDER; returns (exit status, stderr)."""
    r = subprocess.run([os.path.join(HERE, "cluster.sh"), cmd, folder], capture_output=True,
                       text=True)
    return r.returncode, r.stderr


def on_test_cluster(tmp, what, fn):
    """FN() on the test cluster, started in TMP/cluster with SLURM_CONF set, stopped after; exits
    naming WHAT when the cluster does not start."""
    cdir = os.path.join(tmp, "cluster")
    os.makedirs(cdir)
    rc, err = cluster("start", cdir)
    if rc != 0:
        raise SystemExit(what + ": the test cluster did not start: " + err.strip())
    os.environ["SLURM_CONF"] = os.path.join(cdir, "slurm.conf")
    try:
        return fn()
    finally:
        cluster("stop", cdir)
