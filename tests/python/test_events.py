"""The event-stream parser on its own: messages split anywhere across chunks, CRLF line ends,
comments, retry, events without an id."""
from __future__ import annotations

from typing import List

import demd


def parse(chunks: List[bytes]) -> demd.SseParser:
    got: List[demd.Event] = []
    p = demd.SseParser(got.append)
    p.got = got  # type: ignore[attr-defined]
    for c in chunks:
        p.feed(c)
    return p


STREAM = (b"retry: 2000\n\n"
          b"id: 17\nevent: progress\ndata: {\"job_id\":\"a\",\"progress\":0.5}\n\n"
          b": keep-alive\n\n"
          b"id: 18\r\nevent: state\r\ndata: {\"job_id\":\"a\",\"state\":\"succeeded\"}\r\n\r\n"
          b"event: gap\ndata: {\"after\":3,\"next\":9,\"missed\":5,\"detail\":\"x\"}\n\n")


def test_whole_and_split_streams_give_the_same_events() -> None:
    whole = parse([STREAM])
    for cut in range(1, len(STREAM)):
        split = parse([STREAM[:cut], STREAM[cut:]])
        assert split.got == whole.got, cut  # type: ignore[attr-defined]
    ev = whole.got  # type: ignore[attr-defined]
    assert [e.event for e in ev] == ["progress", "state", "gap"]
    assert [e.id for e in ev] == ["17", "18", None]
    assert ev[0].data["progress"] == 0.5 and ev[0].job_id == "a"
    assert ev[1].terminal and not ev[0].terminal
    assert whole.last_id == "18" and whole.retry_ms == 2000


def test_a_message_cut_by_a_dropped_connection_is_not_dispatched() -> None:
    p = parse([STREAM[:60]])
    n = len(p.got)  # type: ignore[attr-defined]
    p.reset()
    p.feed(b"\n\n")
    assert len(p.got) == n  # type: ignore[attr-defined]


def test_the_progress_bar_follows_the_whole_run_not_the_phase() -> None:
    from demd.client import _ProgressBar

    bar = _ProgressBar("j")
    for phase, progress, overall in (("settle", 0.9, 0.27), ("push", 0.1, 0.37), ("push", 0.5, 0.65)):
        bar.update(demd.Event("progress", {"job_id": "j", "phase": phase, "progress": progress, "overall": overall}, "1"))
    assert bar._bar.n == 650
    bar.update(demd.Event("state", {"id": "j", "state": "succeeded"}, "2"))
    assert bar._bar.n == 1000
    bar.close()
