"""Where live audio comes from and how fast: a file at real-time pace (audible where an output device exists),
the same file replayed as fast as the CPU allows or at a fixed speed, or a capture device (sounddevice).

Every source yields blocks of mono float32 samples to the same :class:`~ictus.conduct.live.LiveConductor`, so
``--replay`` runs exactly the causal code that runs live.
"""

from __future__ import annotations

import logging
import os
import queue
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ictus._validate import positive_int
from ictus.errors import DataError, FormatError, ParameterError

logger = logging.getLogger(__name__)

#: Samples per block unless told otherwise.
BLOCK = 512
#: A capture device that delivers nothing for this long has vanished (s).
DEVICE_TIMEOUT_S = 2.0
#: Round-robin real-time priority asked for the conducting thread of a live run (Linux ``SCHED_RR``, 1–99):
#: low, so audio servers and the kernel's own threads still come first, but above every ordinary process.
RT_PRIORITY = 10
SOUNDDEVICE_HINT = "pip install 'ictus[live]' (sounddevice; on Linux also the PortAudio library, e.g. apt install libportaudio2)"


def _sounddevice():
    """The sounddevice module, or one clear error naming what to install."""
    try:
        import sounddevice
    except ImportError:
        raise ParameterError(f"live audio devices need sounddevice: {SOUNDDEVICE_HINT}") from None
    except OSError as exc:  # sounddevice is there but PortAudio is not
        raise ParameterError(f"sounddevice cannot load PortAudio ({exc}): {SOUNDDEVICE_HINT}") from None
    return sounddevice


def list_devices() -> list[dict]:
    """Every PortAudio device: index, name, input and output channels, default sampling rate."""
    sd = _sounddevice()
    out = []
    for i, d in enumerate(sd.query_devices()):
        out.append({"index": i, "name": d["name"], "inputs": int(d["max_input_channels"]),
                    "outputs": int(d["max_output_channels"]), "sample_rate": float(d["default_samplerate"])})  # fmt: skip
    return out


def request_realtime(priority: int = RT_PRIORITY) -> tuple[str, object]:
    """Schedule the calling thread round-robin real-time (``SCHED_RR`` at ``priority``) where the OS allows it.

    On a loaded machine an ordinary process that sleeps until each block's moment waits for a CPU after it
    wakes: that wait, not the block's compute, is the latency tail (docs/live.md, measured). Linux grants
    ``SCHED_RR`` to root, to a user with an ``rtprio`` limit (``/etc/security/limits.conf``) or through
    rtkit; otherwise the run goes on at normal priority and the report says why. Only the calling thread
    is raised: with ``SCHED_RESET_ON_FORK`` neither the threads it starts later nor child processes inherit
    the policy. A thread already real-time at ``priority`` or above (``chrt``) is left as it is.

    Parameters
    ----------
    priority : int
        ``SCHED_RR`` priority, within :func:`os.sched_get_priority_min` … ``max`` (1–99 on Linux).

    Returns
    -------
    (str, object)
        What was obtained (``"SCHED_RR 10"``, ``"SCHED_FIFO 50 (already)"`` or ``"normal (<reason>)"``) and a
        token for :func:`restore_scheduling` (``None`` when nothing was changed).

    Raises
    ------
    ParameterError
        If ``priority`` is not an integer in the range the OS allows for ``SCHED_RR``.
    """
    if not hasattr(os, "sched_setscheduler"):
        return "normal (no real-time scheduling on this platform)", None
    try:
        low, high = os.sched_get_priority_min(os.SCHED_RR), os.sched_get_priority_max(os.SCHED_RR)
    except OSError as exc:
        return f"normal ({exc.strerror or exc})", None
    priority = positive_int(priority, "real-time priority", minimum=low, maximum=high)
    reset = getattr(os, "SCHED_RESET_ON_FORK", 0)  # Linux only
    try:
        before = (os.sched_getscheduler(0), os.sched_getparam(0))
        policy = before[0] & ~reset
        if policy in (os.SCHED_RR, os.SCHED_FIFO) and before[1].sched_priority >= priority:
            name = "SCHED_RR" if policy == os.SCHED_RR else "SCHED_FIFO"
            return f"{name} {before[1].sched_priority} (already)", None
        os.sched_setscheduler(0, os.SCHED_RR | reset, os.sched_param(priority))
    except OSError as exc:  # PermissionError without the privilege; ENOSYS where the call is filtered out
        return f"normal ({exc.strerror or exc})", None
    return f"SCHED_RR {priority}", before


def restore_scheduling(token: object) -> str | None:
    """Undo :func:`request_realtime` (``token`` is what it returned; ``None`` does nothing).

    Returns
    -------
    str or None
        ``None`` when the previous policy is back (or there was nothing to undo), else why it could not be
        restored (logged as a warning too; the thread then keeps the real-time policy).
    """
    if token is None:
        return None
    policy, param = token
    try:
        os.sched_setscheduler(0, policy, param)
    except OSError as exc:
        logger.warning("could not restore the scheduling policy after the live run: %s", exc)
        return str(exc.strerror or exc)
    return None


@dataclass
class FileSource:
    """Blocks of an audio file, decoded as they are needed (bounded memory for any length).

    A file that cannot be opened is a :class:`FormatError` at once; one that turns out corrupt or truncated
    while playing ends the stream with :attr:`error` set (the run then stops cleanly and reports it).
    """

    path: str | os.PathLike
    block: int = BLOCK

    def __post_init__(self) -> None:
        import soundfile as sf

        from ictus.music.audio import decode_error, quiet_decoder

        p = os.fspath(self.path)
        if not os.path.isfile(p):
            raise ParameterError(f"{p}: not a regular file; give an audio file (WAV, FLAC, OGG, MP3)")
        try:
            with quiet_decoder():  # a damaged MP3's resync chatter is not printed: the error line says it
                self._file = sf.SoundFile(p)
        except (RuntimeError, sf.LibsndfileError) as exc:
            raise decode_error(p, exc) from None
        self.sr = int(self._file.samplerate)
        if not 8000 <= self.sr <= 192000:
            raise FormatError(f"{p}: sampling rate {self.sr} Hz is outside 8000..192000 Hz")
        self.channels = int(self._file.channels)
        self.frames = int(self._file.frames)
        self.error: str | None = None
        self.read = 0

    def __iter__(self) -> Iterator[np.ndarray]:
        import soundfile as sf

        try:
            while True:
                try:
                    data = self._file.read(self.block, dtype="float32", always_2d=True)
                except (RuntimeError, sf.LibsndfileError) as exc:
                    self.error = f"audio ended at {self.read / self.sr:.2f} s: {exc}"
                    return
                if data.shape[0] == 0:
                    if self.frames > 0 and self.read < self.frames:
                        self.error = f"audio ended early at {self.read / self.sr:.2f} s of {self.frames / self.sr:.2f} s"
                    return
                mono = data.mean(axis=1) if data.shape[1] > 1 else data[:, 0]
                if not np.isfinite(mono).all():
                    self.error = f"audio has NaN or infinite samples at {self.read / self.sr:.2f} s"
                    return
                self.read += mono.size
                yield mono
        finally:
            self._file.close()


class DeviceSource:
    """Blocks captured from a PortAudio input device (``"default"`` or a name/index from ``--list-devices``)."""

    def __init__(self, device: str, *, block: int = BLOCK, sample_rate: float | None = None) -> None:
        sd = _sounddevice()
        dev = None if device in ("default", "") else (int(device) if device.isdigit() else device)
        try:
            info = sd.query_devices(dev, "input")
        except (ValueError, sd.PortAudioError) as exc:
            raise ParameterError(
                f"--input {device!r}: no such capture device ({exc}); see ictus live --list-devices"
            ) from None
        self.sr = int(sample_rate or info["default_samplerate"])
        self.block = block
        self.error: str | None = None
        self._queue: queue.Queue = queue.Queue(maxsize=256)
        self.overflows = 0

        def callback(indata, frames, t, status):  # PortAudio's thread
            if status.input_overflow:
                self.overflows += 1
            try:
                self._queue.put_nowait(indata.mean(axis=1).astype(np.float32))
            except queue.Full:
                self.overflows += 1

        try:
            self._stream = sd.InputStream(device=dev, channels=1, samplerate=self.sr, blocksize=block,
                                          dtype="float32", callback=callback)  # fmt: skip
            self._stream.start()
        except (sd.PortAudioError, ValueError) as exc:
            raise ParameterError(f"--input {device!r}: cannot open the capture device ({exc})") from None
        self.name = str(info["name"])

    def __iter__(self) -> Iterator[np.ndarray]:
        try:
            while True:
                try:
                    block = self._queue.get(timeout=DEVICE_TIMEOUT_S)
                except queue.Empty:
                    self.error = (
                        f"the capture device stopped delivering audio (nothing for {DEVICE_TIMEOUT_S:g} s)"
                    )
                    return
                yield block
        finally:
            self.close()

    def close(self) -> None:
        try:
            self._stream.stop()
            self._stream.close()
        except Exception:  # the device may already be gone
            pass


class Speaker:
    """Plays the blocks as they are conducted (blocking writes pace the loop at the device's clock)."""

    def __init__(self, sr: int, block: int) -> None:
        sd = _sounddevice()
        try:
            sd.query_devices(None, "output")
            self._stream = sd.OutputStream(samplerate=sr, channels=1, blocksize=block, dtype="float32")
            self._stream.start()
        except (sd.PortAudioError, ValueError) as exc:
            raise ParameterError(f"no audio output device ({exc})") from None

    def write(self, block: np.ndarray) -> None:
        self._stream.write(np.ascontiguousarray(block, dtype=np.float32).reshape(-1, 1))

    def close(self) -> None:
        try:
            self._stream.stop()
            self._stream.close()
        except Exception:
            pass


def run(
    conductor,
    source,
    *,
    speed: float | None = 1.0,
    speaker: Speaker | None = None,
    max_s: float | None = None,
):
    """Feed ``source`` through ``conductor`` block by block.

    ``speed=None`` replays as fast as the CPU allows; ``speed=x`` holds ``x`` times real time (1 = live pace)
    by waiting until each block's moment (the block's arrival is then that moment, as from a device);
    a ``speaker`` paces the loop by its own clock instead. ``max_s`` stops after that much audio.
    Returns ``"end"``; the caller handles interrupts.
    """
    sr = conductor.sr
    start = time.perf_counter()
    consumed = 0
    for block in source:
        if speaker is not None:
            speaker.write(block)
            arrival = time.perf_counter()
        elif speed is not None:
            due = start + (consumed + block.size) / sr / speed
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            arrival = max(due, time.perf_counter()) if delay > 0 else time.perf_counter()
        else:
            arrival = time.perf_counter()
        consumed += block.size
        conductor.process(block, arrival=arrival)
        if max_s is not None and consumed >= max_s * sr:
            break
    if getattr(source, "error", None):
        raise DataError(source.error)
    return "end"


class LiveSession:
    """One live run: a source, a conductor and its sinks; measure, report and write what happened.

    The caller runs :meth:`run` inside ``try`` and always calls :meth:`stop` (end of input, Ctrl+C, SIGTERM or
    an error): the hand finishes its bar and rests, the sinks are closed, and :meth:`report` / :meth:`write`
    keep everything up to that moment.
    """

    def __init__(self, conductor, source, *, speed: float | None = 1.0, speaker: Speaker | None = None,
                 max_s: float | None = None, realtime: bool = False) -> None:  # fmt: skip
        self.conductor = conductor
        self.realtime = realtime
        self.scheduling = "normal"
        self.source = source
        self.speed = speed
        self.speaker = speaker
        self.max_s = max_s
        self.ended = "running"
        self.wall_s = 0.0
        self._t0 = 0.0

    def run(self) -> None:
        """Conduct the source to its end (``realtime``: at real-time scheduling priority while it runs, where
        allowed — a live run's latency tail on a loaded machine is the wait for a CPU, not the compute)."""
        token = None
        self._t0 = time.perf_counter()
        try:  # asked for inside the try: an interrupt right after the grant still gives it back
            if self.realtime:
                self.scheduling, token = request_realtime()
                logger.debug("live run scheduling: %s", self.scheduling)
            run(self.conductor, self.source, speed=self.speed, speaker=self.speaker, max_s=self.max_s)
            self.ended = "end of input"
        finally:
            self.wall_s = time.perf_counter() - self._t0
            failed = restore_scheduling(token)
            if failed is not None:
                self.scheduling += f" (not given back: {failed})"

    def stop(self, reason: str | None = None) -> None:
        if reason is not None:
            self.ended = reason
        try:
            self.conductor.finish()
        finally:
            self.conductor.close()
            if self.speaker is not None:
                self.speaker.close()

    def report(self, reference: np.ndarray | None = None) -> dict:
        from ictus.conduct.live_report import cost_scores, live_scores

        c = self.conductor
        audio_s = c.time
        out: dict = {"ended": self.ended, "audio_s": round(audio_s, 4), "wall_s": round(self.wall_s, 4),
                     "x_real_time": round(audio_s / self.wall_s, 2) if self.wall_s > 0 else None,
                     "scheduling": self.scheduling, "rate": c.rate, "sample_rate": c.sr, "block": getattr(self.source, "block", None),
                     "method": c.tracker.method, "meter": c.gesture.meter, "n_ticks": c.stats.n_ticks,
                     "bpm_final": float(c.tracker.state.bpm) if np.isfinite(c.tracker.state.bpm) else None}  # fmt: skip
        keys = ("f_measure", "cmlt", "amlt", "lock_beats", "goal_error_ms_median", "goal_error_ms_p95")
        if reference is not None:
            out.update(live_scores(reference, c.beat_times(), c.goal_times()))
        else:
            out.update({k: None for k in keys})
            out["n_beats"] = len(c.tracker.state.beats)
        out.update(cost_scores(c.stats.block_s, c.stats.latency_s, c.stats.jerk_peak, c.stats.block_cpu_s))
        return out
