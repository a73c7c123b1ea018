"""The live run's scheduling: a paced run asks for real-time priority while it conducts, and gives it back."""

from __future__ import annotations

import os

import pytest
from test_adapt import make_gesture

from click_audio import SR, clicks
from ictus.conduct import live_run
from ictus.conduct.live import LiveConductor
from ictus.conduct.live_run import FileSource, LiveSession, request_realtime, restore_scheduling
from ictus.errors import ParameterError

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


def test_a_scheduler_that_cannot_be_queried_is_reported(monkeypatch):
    def unavailable(*args):
        raise OSError(38, "Function not implemented")  # a sandbox that filters the call out

    monkeypatch.setattr(os, "sched_getscheduler", unavailable)
    assert request_realtime() == ("normal (Function not implemented)", None)


@pytest.mark.parametrize(
    ("policy", "priority", "expected", "changed"),
    [
        ("SCHED_FIFO", 50, "SCHED_FIFO 50 (already)", False),  # started under chrt: never lowered
        ("SCHED_RR", 10, "SCHED_RR 10 (already)", False),
        ("SCHED_RR", 5, "SCHED_RR 10", True),
        ("SCHED_OTHER", 0, "SCHED_RR 10", True),
    ],
)
def test_an_existing_real_time_policy_is_kept_unless_lower(monkeypatch, policy, priority, expected, changed):
    calls = []
    monkeypatch.setattr(os, "sched_getscheduler", lambda pid: getattr(os, policy))
    monkeypatch.setattr(os, "sched_getparam", lambda pid: os.sched_param(priority))
    monkeypatch.setattr(os, "sched_setscheduler", lambda *args: calls.append(args))
    got, token = request_realtime()
    assert got == expected and bool(calls) == changed and (token is not None) == changed


@pytest.mark.parametrize("priority", [0, 100, 10.5, True, "10"])
def test_a_bad_priority_is_a_parameter_error(priority):
    with pytest.raises(ParameterError, match="real-time priority"):
        request_realtime(priority)


class _Interrupted:
    """The blocks of ``source``, then Ctrl+C after ``n`` of them."""

    def __init__(self, source, n: int) -> None:
        self.source, self.n, self.block = source, n, source.block

    def __iter__(self):
        for i, block in enumerate(self.source):
            if i == self.n:
                raise KeyboardInterrupt
            yield block


def test_an_interrupted_run_gives_the_priority_back(tmp_path):
    before = os.sched_getscheduler(0), os.sched_getparam(0)
    session, sink = _session(tmp_path, realtime=True, speed=8.0)
    session.source = _Interrupted(session.source, 40)
    with pytest.raises(KeyboardInterrupt):
        _run(session, sink)
    assert (os.sched_getscheduler(0), os.sched_getparam(0)) == before
    if session.scheduling.startswith("SCHED_RR"):  # granted (root here): it held SCHED_RR until the interrupt
        assert os.SCHED_RR in sink.policies


def test_a_policy_that_cannot_be_given_back_is_reported_and_hides_no_error(tmp_path, monkeypatch):
    calls = []

    def set_once(*args):  # granted, then refused when the run gives it back (nothing really changes here)
        calls.append(args)
        if len(calls) > 1:
            raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_getscheduler", lambda pid: os.SCHED_OTHER)
    monkeypatch.setattr(os, "sched_getparam", lambda pid: os.sched_param(0))
    monkeypatch.setattr(os, "sched_setscheduler", set_once)
    session, sink = _session(tmp_path, realtime=True, speed=8.0)
    _run(session, sink)
    assert session.scheduling == f"SCHED_RR {live_run.RT_PRIORITY} (not given back: Operation not permitted)"
    assert session.report()["scheduling"] == session.scheduling
    calls.clear()
    session, sink = _session(tmp_path, realtime=True, speed=8.0)
    session.source = _Interrupted(session.source, 5)
    with pytest.raises(KeyboardInterrupt):  # the run's own exception, not the failed restore's
        _run(session, sink)
    assert len(calls) == 2
