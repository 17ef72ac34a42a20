"""Server-Sent Events: the parser of demd's event streams and the events it yields.

The daemon's streams (``/api/v1/events``, ``/api/v1/jobs/{id}/events``) send messages of an
``id`` (global, strictly increasing), an ``event`` name (``state``, ``progress``, ``frame``,
``gap``) and one JSON ``data`` line; comment lines (``: keep-alive``) and ``retry:`` lines carry
no event. The parser follows the WHATWG event-stream rules for the fields demd uses.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional

TERMINAL_STATES = ("succeeded", "failed", "cancelled")


@dataclass(frozen=True)
class Event:
    """One event of a stream.

    Attributes:
        event: ``state``, ``progress``, ``frame`` or ``gap``.
        data: the parsed JSON data (every event but ``gap`` carries ``job_id``).
        id: the event's id (send it as Last-Event-ID to resume after it); None for the events
            the daemon sends without one (``gap``, and the final state of a job that had
            already ended).
    """

    event: str
    data: Dict[str, Any] = field(default_factory=dict)
    id: Optional[str] = None

    @property
    def job_id(self) -> Optional[str]:
        """The job the event is about (None for ``gap``)."""
        return self.data.get("job_id")

    @property
    def terminal(self) -> bool:
        """True for a ``state`` event of a job that has ended."""
        return self.event == "state" and self.data.get("state") in TERMINAL_STATES


class SseParser:
    """Feeds bytes in, calls ``on_event`` with each complete :class:`Event`.

    ``last_id`` is the id of the last event dispatched with one; ``retry_ms`` the reconnection
    delay the server asked for (None until it does). Not thread-safe: one parser per stream.
    """

    def __init__(self, on_event: Callable[[Event], None]) -> None:
        self._on_event = on_event
        self._buf = b""
        self._id: Optional[str] = None
        self._event = ""
        self._data: List[str] = []
        self.last_id: Optional[str] = None
        self.retry_ms: Optional[int] = None

    def feed(self, chunk: bytes) -> None:
        """Parses ``chunk``; a line cut at its end waits for the next chunk."""
        self._buf += chunk
        while True:
            nl = self._buf.find(b"\n")
            if nl < 0:
                break
            line = self._buf[:nl]
            self._buf = self._buf[nl + 1:]
            if line.endswith(b"\r"):
                line = line[:-1]
            self._line(line.decode("utf-8", errors="replace"))

    def reset(self) -> None:
        """Drops a half-received message (the connection broke in the middle of it)."""
        self._buf = b""
        self._id, self._event, self._data = None, "", []

    def _line(self, line: str) -> None:
        if line == "":
            if self._data:
                text = "\n".join(self._data)
                try:
                    data = json.loads(text)
                except ValueError:
                    data = {"text": text}
                if self._id is not None:
                    self.last_id = self._id
                self._on_event(Event(self._event or "message", data if isinstance(data, dict) else {"value": data}, self._id))
            self._id, self._event, self._data = None, "", []
            return
        if line.startswith(":"):
            return
        name, _, value = line.partition(":")
        if value.startswith(" "):
            value = value[1:]
        if name == "id":
            self._id = value
        elif name == "event":
            self._event = value
        elif name == "data":
            self._data.append(value)
        elif name == "retry" and value.isdigit():
            self.retry_ms = int(value)
