"""Fixtures of the Python client's tests: a real demd (DEMD_BIN, default build/server/demd)
started on a free loopback port with a temporary data folder, and a TCP proxy in front of it
that can cut a connection in the middle of an event stream."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Iterator, List

import pytest
import requests

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))  # the package from the source tree (no install needed)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Daemon:
    """A demd process; ``url`` is its address."""

    def __init__(self, tmp: Path, *args: str) -> None:
        binary = os.environ.get("DEMD_BIN", str(ROOT / "build" / "server" / "demd"))
        if not Path(binary).exists():
            pytest.skip(f"no demd at {binary} (build it, or set DEMD_BIN)")
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log = open(tmp / "demd.log", "wb")
        self.proc = subprocess.Popen(
            [binary, "--listen", f"127.0.0.1:{self.port}", "--data", str(tmp / "data"),
             "--workers", "1", "--threads-per-job", "1", *args],
            stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            try:
                if requests.get(self.url + "/api/v1/health", timeout=1).status_code in (200, 401):
                    return  # (401: it needs a token, and it answers)
            except requests.ConnectionError:
                time.sleep(0.05)
            if self.proc.poll() is not None:
                break
        self.stop()
        raise RuntimeError("demd did not start: " + (tmp / "demd.log").read_text())

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


@pytest.fixture(scope="package")
def daemon(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Daemon]:
    d = Daemon(tmp_path_factory.mktemp("demd"))
    yield d
    d.stop()


class CuttingProxy:
    """Forwards 127.0.0.1:port to the daemon. The first connection whose request asks for an
    event stream is cut (both sockets closed) once ``cut_after`` event ids have gone through
    it; ``requests`` records each request's head, to see what the client sent back."""

    def __init__(self, upstream_port: int, cut_after: int) -> None:
        self.cut_after = cut_after
        self.upstream = upstream_port
        self.requests: List[bytes] = []
        self.cuts = 0
        self._sock = socket.socket()
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.listen(16)
        self.port = self._sock.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        self._lock = threading.Lock()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                c, _ = self._sock.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(c,), daemon=True).start()

    def _serve(self, c: socket.socket) -> None:
        u = socket.create_connection(("127.0.0.1", self.upstream))
        head = c.recv(65536)
        with self._lock:
            self.requests.append(head)
            cut = b"/events" in head.split(b"\r\n", 1)[0] and self.cuts == 0
            if cut:
                self.cuts = 1
        u.sendall(head)

        def up() -> None:
            try:
                while (b := c.recv(65536)):
                    u.sendall(b)
            except OSError:
                pass

        threading.Thread(target=up, daemon=True).start()
        seen = 0
        try:
            while (b := u.recv(65536)):
                c.sendall(b)
                seen += b.count(b"\nid: ") + (1 if b.startswith(b"id: ") else 0)
                if cut and seen >= self.cut_after:
                    break
        except OSError:
            pass
        for s in (c, u):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()

    def close(self) -> None:
        self._sock.close()
