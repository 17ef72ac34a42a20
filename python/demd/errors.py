"""Errors of the demd client.

Every error the daemon answers is an RFC 9457 problem (``application/problem+json``); the client
raises it as a :class:`ProblemError` (or the subclass for its status) that carries the problem's
fields. A job that fails local validation raises :class:`InvalidJob` with the same fields and
messages the daemon's 422 would carry, without a request.
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional


class DemdError(Exception):
    """Base class of every error this package raises."""


class ProblemError(DemdError):
    """An RFC 9457 problem answered by the daemon (or found by local validation).

    Attributes:
        status: the HTTP status (e.g. 422).
        type: the problem type, ``urn:demd:problem:NAME`` or ``about:blank``.
        title: the short title (e.g. ``"Invalid Job"``).
        detail: what went wrong, in words.
        errors: every problem found: ``{"pointer", "message"}`` for a job's fields (422),
            ``{"parameter", "message"}`` for a query parameter (400); empty when none.
        headers: the response's headers (e.g. ``Retry-After``, ``Allow``); empty for local ones.
        local: True when local validation raised it, before any request.
    """

    def __init__(self, status: int, type: str, title: str, detail: str,
                 errors: Optional[List[Dict[str, Any]]] = None,
                 headers: Optional[Mapping[str, str]] = None, local: bool = False) -> None:
        self.status = status
        self.type = type
        self.title = title
        self.detail = detail
        self.errors: List[Dict[str, Any]] = list(errors or [])
        self.headers: Dict[str, str] = dict(headers or {})
        self.local = local
        super().__init__(self._text())

    @property
    def problem(self) -> Dict[str, Any]:
        """The problem as the daemon sends it (``errors`` only when there are some)."""
        p: Dict[str, Any] = {"type": self.type, "title": self.title, "status": self.status,
                             "detail": self.detail}
        if self.errors:
            p["errors"] = self.errors
        return p

    def _text(self) -> str:
        lines = [f"{self.status} {self.title}: {self.detail}"]
        for e in self.errors:
            where = e.get("pointer", e.get("parameter", ""))
            lines.append(f"  {where}: {e.get('message', '')}")
        return "\n".join(lines)

    @classmethod
    def from_response(cls, status: int, body: Any, headers: Mapping[str, str]) -> "ProblemError":
        """The problem of an error response: the subclass for ``status``, its fields from
        ``body`` (a parsed problem+json object, or anything else for a bare status)."""
        sub = _BY_STATUS.get(status, ProblemError)
        if isinstance(body, dict) and "title" in body:
            return sub(status, str(body.get("type", "about:blank")), str(body.get("title", "")),
                       str(body.get("detail", "")), body.get("errors") or [], headers)
        return sub(status, "about:blank", f"HTTP {status}", str(body)[:500], [], headers)


class BadRequest(ProblemError):
    """400: a malformed body, a bad query parameter or Idempotency-Key."""


class Unauthorized(ProblemError):
    """401: the daemon needs a bearer token (``Client(token=...)`` or ``$DEMD_TOKEN``)."""


class NotFound(ProblemError):
    """404: no such job, packing, field or frame, or a file the job has not written."""


class Conflict(ProblemError):
    """409: the job's state does not allow it (cancel of an ended job, retry of a live one...)."""


class Gone(ProblemError):
    """410: the job's files were deleted."""


class InvalidJob(ProblemError):
    """422: the job breaks the schema (``invalid-job``) or the daemon's limits
    (``limits-exceeded``); ``errors`` lists every ``{"pointer", "message"}``."""


class Unavailable(ProblemError):
    """503: the queue is full, too many streams are open, or the daemon is stopping."""


class InsufficientStorage(ProblemError):
    """507: the daemon's disk is (nearly) full; nothing was stored."""


_BY_STATUS = {400: BadRequest, 401: Unauthorized, 404: NotFound, 409: Conflict, 410: Gone,
              422: InvalidJob, 503: Unavailable, 507: InsufficientStorage}


class JobFailed(DemdError):
    """A waited-for job ended in ``failed`` or ``cancelled`` (``Client.wait(check=True)``).

    Attributes:
        job: the job object at its end (``state``, ``error``...).
    """

    def __init__(self, job: Dict[str, Any]) -> None:
        self.job = job
        msg = f"job {job.get('id')} {job.get('state')}"
        if job.get("error"):
            msg += f": {job['error']}"
        super().__init__(msg)


class StreamError(DemdError):
    """The event stream could not be (re)opened within the allowed reconnections."""
