"""The live run's scheduling: a paced run asks for real-time priority while it conducts, and gives it back."""

from __future__ import annotations

import os

import pytest
from test_adapt import make_gesture
from test_live import SR, clicks

from ictus.conduct import live_run
from ictus.conduct.live import LiveConductor
from ictus.conduct.live_run import FileSource, LiveSession, request_realtime, restore_scheduling

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="no POSIX scheduling API")


class _PolicySink:
    """Records the scheduling policy of the thread that delivers the ticks."""

    def __init__(self) -> None:
        self.policies: set[int] = set()

    def tick(self, t, position, velocity) -> None:
        self.policies.add(os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK)

    def beat(self, event) -> None:
        pass

    def tempo(self, bpm) -> None:
        pass

    def close(self) -> None:
        pass


def _session(tmp_path, *, realtime: bool, speed: float | None = 4.0) -> tuple[LiveSession, _PolicySink]:
    import soundfile as sf

    y, _ = clicks(110.0, 3.0)
    sf.write(tmp_path / "clicks.wav", y, SR)
    sink = _PolicySink()
    conductor = LiveConductor(make_gesture(), sr=SR, rate=100.0, sinks=[sink])
    return LiveSession(conductor, FileSource(tmp_path / "clicks.wav"), speed=speed, realtime=realtime), sink


def _run(session: LiveSession, sink: _PolicySink) -> set[int]:
    """Run and stop; the policies seen while the music played (``stop`` finishes the bar afterwards)."""
    try:
        session.run()
        return set(sink.policies)
    finally:
        session.stop()


def test_a_paced_run_conducts_at_real_time_priority_and_gives_it_back(tmp_path):
    before = os.sched_getscheduler(0), os.sched_getparam(0)
    session, sink = _session(tmp_path, realtime=True)
    playing = _run(session, sink)
    assert (os.sched_getscheduler(0), os.sched_getparam(0)) == before  # restored after the run …
    assert os.SCHED_RR not in sink.policies - playing  # … before the bar was finished
    assert session.report()["scheduling"] == session.scheduling
    if session.scheduling == f"SCHED_RR {live_run.RT_PRIORITY}":
        assert playing == {os.SCHED_RR}  # every tick while the music played was computed at that priority
    else:  # not permitted here (no privilege, no rtprio limit): said so, and conducted anyway
        assert session.scheduling.startswith("normal (") and playing == {before[0]}
    assert session.conductor.stats.n_ticks > 250


def test_a_refused_request_is_reported_and_the_run_goes_on(tmp_path, monkeypatch):
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    assert request_realtime() == ("normal (Operation not permitted)", None)
    session, sink = _session(tmp_path, realtime=True)
    assert _run(session, sink) == {os.sched_getscheduler(0)}
    assert session.scheduling == "normal (Operation not permitted)" and session.conductor.tracker.state.beats


def test_a_platform_without_real_time_scheduling_says_so(monkeypatch):
    monkeypatch.delattr(os, "sched_setscheduler")
    assert request_realtime() == ("normal (no real-time scheduling on this platform)", None)
    restore_scheduling(None)  # nothing to undo


def test_a_replay_keeps_normal_priority(tmp_path):
    session, sink = _session(tmp_path, realtime=False, speed=None)
    assert _run(session, sink) == {os.sched_getscheduler(0)}
    assert session.scheduling == "normal"
