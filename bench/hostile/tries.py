#!/usr/bin/env python3
"""tries.py: the hostile-client and failing-disk tries of docs/operations.md against a real demd.

    /usr/bin/python3 bench/hostile/tries.py [--demd build/server/demd] [--only NAME,...]

Starts demd on free loopback ports with temporary data folders (a tmpfs for the full-disk try,
which needs root), runs each try, prints one line per figure and a closing 'N passed, N failed'.
Loopback only; standard library only. Each try states what the daemon must do; a figure that
breaks it fails the try.
"""
import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


class Demd:
    def __init__(self, binary, data, *extra):
        self.port = free_port()
        self.data = data
        self.log = open(os.path.join(os.path.dirname(data), "demd-%d.log" % self.port), "w")
        self.proc = subprocess.Popen([binary, "--listen", "127.0.0.1:%d" % self.port, "--data", data,
                                      "--workers", "1", "--threads-per-job", "1", *extra],
                                     stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(200):
            try:
                if self.get("/api/v1/health")[0] == 200:
                    return
            except OSError:
                pass
            if self.proc.poll() is not None:
                raise RuntimeError("demd exited with %s" % self.proc.returncode)
            time.sleep(0.05)
        raise RuntimeError("demd did not answer")

    def request(self, method, path, body=None, headers=None, timeout=30):
        req = urllib.request.Request("http://127.0.0.1:%d%s" % (self.port, path), data=body,
                                     method=method, headers=headers or {})
        try:
            with urllib.request.urlopen(req, timeout=timeout) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.read()

    def get(self, path, timeout=30):
        return self.request("GET", path, timeout=timeout)

    def post_job(self, job, headers=None):
        h = {"Content-Type": "application/json"}
        h.update(headers or {})
        return self.request("POST", "/api/v1/jobs", json.dumps(job).encode(), h)

    def rss_mb(self):
        with open("/proc/%d/status" % self.proc.pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
        return 0.0

    def raw(self, data, read=True, timeout=10):
        s = socket.create_connection(("127.0.0.1", self.port))
        s.settimeout(timeout)
        try:
            s.sendall(data)
        except OSError:  # the daemon refused and closed before taking it all: read its answer
            pass
        out = b""
        if read:
            try:
                while True:
                    b = s.recv(65536)
                    if not b:
                        break
                    out += b
            except socket.timeout:
                pass
        s.close()
        return out

    def stop(self, sig=signal.SIGTERM, wait=30):
        t0 = time.time()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(wait)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return time.time() - t0


EP = {"scene": "earth_pressure", "params": {"d50": 0.01, "count": 150, "length": 0.15, "height": 0.1,
                                            "wall_velocity": 0.2, "u_over_h_end": 0.01}}
TINY = {"scene": "box_settle", "params": {"count": 10, "duration": 0.001}}
LONG = {"scene": "box_settle", "params": {"count": 100, "duration": 30.0}}

results = []


def figure(name, value, ok):
    results.append(ok)
    print("%-4s %-62s %s" % ("ok" if ok else "FAIL", name, value), flush=True)


def try_packing(binary, tmp):
    d = Demd(binary, os.path.join(tmp, "data"))
    fifo = os.path.join(tmp, "fifo")
    os.mkfifo(fifo)
    for ref in ["../../../../../../etc/shadow", "/etc/passwd", "/dev/zero", fifo]:
        job = json.loads(json.dumps(EP))
        job["params"]["packing"] = ref
        t0 = time.time()
        st, body = d.post_job(job)
        dt = time.time() - t0
        leak = b"root:" in body
        figure("packing %s" % ref[-24:], "%d in %.3f s, file content in reply: %s" % (st, dt, leak),
               st == 422 and not leak and dt < 2)
    st, _ = d.get("/api/v1/health")
    figure("health after the packing tries", st, st == 200)
    d.stop()


def try_streams(binary, tmp):
    d = Demd(binary, os.path.join(tmp, "data"))
    socks = []
    refused = 0
    for _ in range(70):
        s = socket.create_connection(("127.0.0.1", d.port))
        s.sendall(b"GET /api/v1/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        socks.append(s)
    for s in socks:
        s.settimeout(5)
        if b" 503 " in s.recv(4096).split(b"\r\n")[0]:
            refused += 1
    figure("70 event streams: refused with 503 past --max-streams 32", refused, refused == 38)
    t0 = time.time()
    st, _ = d.get("/api/v1/health", timeout=30)
    h = time.time() - t0
    figure("health with 32 streams open", "%d in %.3f s" % (st, h), st == 200 and h < 1)
    t0 = time.time()
    st, _ = d.post_job(TINY)
    p = time.time() - t0
    figure("a submission with 32 streams open", "%d in %.3f s" % (st, p), st == 201 and p < 1)
    trick = []
    for _ in range(60):
        s = socket.create_connection(("127.0.0.1", d.port))
        s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: 1")
        trick.append(s)
    time.sleep(0.3)
    t0 = time.time()
    st, _ = d.get("/api/v1/health", timeout=30)
    h = time.time() - t0
    figure("health with 32 streams and 60 header tricklers", "%d in %.3f s" % (st, h), st == 200 and h < 2)
    st, _ = d.post_job(LONG)
    time.sleep(1.0)
    dt = d.stop()
    figure("SIGTERM with a running job, 32 streams, 60 tricklers", "exit in %.2f s" % dt, dt < 5)
    for s in socks + trick:
        s.close()
    log = open(d.log.name).read()
    figure("the running job went back to the queue to resume", "stopped by daemon shutdown" in log,
           "stopped by daemon shutdown" in log)


def try_bodies(binary, tmp):
    d = Demd(binary, os.path.join(tmp, "data"))
    rss0 = d.rss_mb()
    s = socket.create_connection(("127.0.0.1", d.port))
    s.settimeout(10)
    s.sendall(b"POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
              b"Transfer-Encoding: chunked\r\n\r\n")
    sent = 0
    chunk = b"100000\r\n" + b"a" * 0x100000 + b"\r\n"
    try:
        while sent < 600:
            s.sendall(chunk)
            sent += 1
    except OSError:
        pass
    try:
        head = s.recv(4096).split(b"\r\n")[0].decode()
    except OSError:
        head = "(closed)"
    s.close()
    rss1 = d.rss_mb()
    figure("a chunked upload (up to 600 MiB)", "%s after %d MiB sent, RSS %.0f -> %.0f MB" %
           (head, sent, rss0, rss1), "411" in head and rss1 - rss0 < 50)
    out = d.raw(b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n" +
                b"".join(b"X-H%d: %s\r\n" % (i, b"h" * 8000) for i in range(2500)) + b"\r\n")
    rss2 = d.rss_mb()
    head = out.split(b"\r\n")[0].decode() if out else "(closed)"
    figure("20 MB of headers", "%s, RSS %.0f MB" % (head, rss2), "431" in head and rss2 - rss0 < 50)
    out = d.raw(b"POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n\r\n")
    figure("a POST without Content-Length", out.split(b"\r\n")[0].decode(),
           b" 411 " in out.split(b"\r\n")[0])
    out = d.raw(b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " + b"p" * 8500 + b"\r\n\r\n")
    figure("an 8.5 KB header line", out.split(b"\r\n")[0].decode(), b" 431 " in out.split(b"\r\n")[0])
    out = d.raw(b"POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                b"Content-Encoding: gzip\r\nContent-Length: 10\r\n\r\n0123456789")
    figure("a gzip body", out.split(b"\r\n")[0].decode(), b" 415 " in out.split(b"\r\n")[0])
    d.stop()


def try_cross_site(binary, tmp):
    d = Demd(binary, os.path.join(tmp, "data"))
    st, _ = d.request("POST", "/api/v1/jobs", json.dumps(TINY).encode(),
                      {"Content-Type": "text/plain", "Origin": "http://evil.example"})
    figure("text/plain POST from a foreign Origin", st, st == 403)
    st, _ = d.request("POST", "/api/v1/jobs", json.dumps(TINY).encode(), {"Content-Type": "text/plain"})
    figure("text/plain POST", st, st == 415)
    st, _ = d.post_job(TINY, {"Host": "rebound.example:%d" % d.port})
    figure("a POST whose Host is another name (DNS rebinding)", st, st == 421)
    st, _ = d.post_job(TINY, {"Origin": "http://127.0.0.1:%d" % d.port})
    figure("the console's own POST", st, st == 201)
    d.stop()


def try_two_daemons_and_listen(binary, tmp):
    data = os.path.join(tmp, "data")
    d = Demd(binary, data)
    r = subprocess.run([binary, "--listen", "127.0.0.1:%d" % free_port(), "--data", data],
                       capture_output=True, text=True, timeout=30)
    figure("a second daemon on the same data folder", "exit %d: %s" % (r.returncode, r.stderr.strip()[-90:]),
           r.returncode != 0 and "another demd" in r.stderr)
    d.stop()
    r = subprocess.run([binary, "--listen", "127.0.0.1.example.com:%d" % free_port(), "--data",
                        os.path.join(tmp, "data2")], capture_output=True, text=True, timeout=30)
    figure("--listen 127.0.0.1.example.com without a token", "exit %d" % r.returncode,
           r.returncode != 0 and "token" in r.stderr)


def try_listing_memory(binary, tmp):
    d = Demd(binary, os.path.join(tmp, "data"), "--max-queue", "1000")
    for _ in range(500):
        d.post_job(TINY)
    rss0 = d.rss_mb()
    for _ in range(100):
        d.get("/api/v1/jobs?limit=500")
    rss1 = d.rss_mb()
    figure("RSS after 100 listings of 500 jobs", "%.0f -> %.0f MB" % (rss0, rss1), rss1 < 150)
    d.stop()


def try_full_disk(binary, tmp):
    mnt = os.path.join(tmp, "mnt")
    os.makedirs(mnt)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", mnt]).returncode != 0:
        print("skip full disk: cannot mount a tmpfs (not root?)")
        return
    try:
        data = os.path.join(mnt, "data")
        d = Demd(binary, data, "--min-free-bytes", "1048576")
        st, _ = d.post_job(TINY)
        filler = os.path.join(mnt, "filler")
        with open(filler, "wb") as f:
            try:
                while True:
                    f.write(b"x" * 65536)
                    f.flush()
            except OSError:
                pass
        time.sleep(2.5)
        h = json.loads(d.get("/api/v1/health")[1])
        figure("health on a full disk", "%s: %s" % (h["status"], h.get("storage", {}).get("detail", "")[:60]),
               h["status"] == "degraded")
        st, _ = d.post_job(TINY)
        figure("a submission on a full disk", st, st == 507)
        figure("the daemon is up on a full disk", d.proc.poll() is None, d.proc.poll() is None)
        d.stop()
        d = Demd(binary, data, "--min-free-bytes", "1048576")
        st, body = d.get("/api/v1/jobs")
        figure("a start on a full disk serves the jobs", "%d, %d jobs" % (st, len(json.loads(body)["jobs"])),
               st == 200)
        os.remove(filler)
        time.sleep(2.5)
        st, _ = d.post_job(TINY)
        figure("a submission once space is back", st, st == 201)
        d.stop()
    finally:
        subprocess.run(["umount", "-l", mnt])


TRIES = [("packing", try_packing), ("streams", try_streams), ("bodies", try_bodies),
         ("cross_site", try_cross_site), ("daemons", try_two_daemons_and_listen),
         ("listing", try_listing_memory), ("disk", try_full_disk)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--demd", default=os.path.join(REPO, "build/server/demd"))
    ap.add_argument("--only", default="", help="comma-separated tries: " + ",".join(n for n, _ in TRIES))
    a = ap.parse_args()
    only = set(filter(None, a.only.split(",")))
    for name, fn in TRIES:
        if only and name not in only:
            continue
        tmp = tempfile.mkdtemp(prefix="demd-tries-")
        print("# %s" % name, flush=True)
        try:
            fn(a.demd, tmp)
        except Exception as e:  # a try that breaks is a failure, the others still run
            figure("%s raised" % name, repr(e)[:100], False)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    print("%d passed, %d failed" % (results.count(True), results.count(False)))
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
