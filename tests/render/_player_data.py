"""Synthetic performances and audio for the web player tests (no dependency on the conduct engine).

A four-beat pattern is a periodic cubic spline through goal and rebound points (``splrep(per=True)``); its
goal points are mapped onto accelerating beats by piecewise-linear time, and the audio has a click on every
beat (louder on the downbeats) over a soft tone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf
from scipy.interpolate import splev, splrep

from ictus.data import CHANNELS_2D
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.types import Beats, Trajectory

PERIOD = 2.0  # s per bar of the generalised gesture
DURATION = 7.0  # s of audio
SR = 22050  # Hz
# (bar phase, x, y) in metres: beat 1 down, 2 left, 3 right, 4 up, with rebounds in between
_POINTS = np.array(
    [
        (0.00, 0.00, -0.20),
        (0.12, -0.03, -0.02),
        (0.25, -0.16, -0.12),
        (0.37, -0.02, -0.06),
        (0.50, 0.18, -0.13),
        (0.62, 0.12, 0.02),
        (0.75, 0.03, 0.00),
        (0.87, 0.00, 0.14),
        (1.00, 0.00, -0.20),
    ]
)


def four_beat_gesture(*, scale: float = 1.0, mirror: bool = False) -> GeneralisedGesture:
    """A periodic four-beat pattern (one bar of ``PERIOD`` s) as a GeneralisedGesture."""
    t = _POINTS[:, 0] * PERIOD
    x = _POINTS[:, 1] * scale * (-1.0 if mirror else 1.0)
    y = _POINTS[:, 2] * scale
    tck_x = splrep(t, x, k=3, per=True)
    tck_y = splrep(t, y, k=3, per=True, t=tck_x[0][4:-4])
    knots = tck_x[0]
    n = knots.size - 4
    cx, cy = tck_x[1][:n], tck_y[1][:n]
    # fitted velocity channels: the derivative sampled and refitted on the same knots
    tt = np.linspace(0, PERIOD, 200)
    vx = splev(tt, tck_x, der=1)
    vy = splev(tt, tck_y, der=1)
    vx[-1], vy[-1] = vx[0], vy[0]
    cvx = splrep(tt, vx, k=3, per=True, t=knots[4:-4], task=-1)[1][:n]
    cvy = splrep(tt, vy, k=3, per=True, t=knots[4:-4], task=-1)[1][:n]
    return GeneralisedGesture(
        knots=knots,
        coefs=np.column_stack([cx, cy, cvx, cvy]),
        period=PERIOD,
        channels=CHANNELS_2D,
        meter=4,
        keypoint_times=np.arange(4) * PERIOD / 4,
        method="test-spline",
    )


def accelerating_beats(duration: float = DURATION) -> Beats:
    """Beats from 0.5 s on, accelerating from 100 to about 140 BPM."""
    times, t, ibi = [], 0.5, 0.6
    while t < duration - 0.2:
        times.append(t)
        t += ibi
        ibi = max(0.43, ibi * 0.97)
    times = np.array(times)
    return Beats(times=times, beat_in_bar=(np.arange(times.size) % 4) + 1, meter=4, source="synthesised")


def conduct(gesture: GeneralisedGesture, beats: Beats, *, rate: float = 100.0, duration: float = DURATION):
    """Map the gesture's goal points onto the beats (piecewise-linear time) and scale by a loudness gain."""
    t = np.arange(round(duration * rate)) / rate
    bt = beats.times
    # gesture time of every beat: beat k sits on goal point k (bar phase k / meter)
    tau_b = np.arange(bt.size) * gesture.period / gesture.meter
    first_slope = (tau_b[1] - tau_b[0]) / (bt[1] - bt[0])
    last_slope = (tau_b[-1] - tau_b[-2]) / (bt[-1] - bt[-2])
    tau = np.interp(t, bt, tau_b)
    tau = np.where(t < bt[0], tau_b[0] + (t - bt[0]) * first_slope, tau)
    tau = np.where(t > bt[-1], tau_b[-1] + (t - bt[-1]) * last_slope, tau)
    dtau = np.gradient(tau, t)
    gain = 0.8 + 0.2 * np.sin(2 * np.pi * t / duration)
    pos = gesture.position(tau) * gain[:, None]
    vel = gesture.derivative_velocity(tau) * (dtau * gain)[:, None]
    return Trajectory(
        t=t, position=pos, velocity=vel, channels=CHANNELS_2D, beats=beats, rate=rate, gain=gain
    )


def write_wav(path: Path, beats: Beats, *, duration: float = DURATION) -> Path:
    """Clicks on the beats (downbeats louder and higher) over a soft 220 Hz tone, 16-bit mono WAV."""
    n = round(duration * SR)
    t = np.arange(n) / SR
    y = 0.08 * np.sin(2 * np.pi * 220.0 * t)
    click_t = np.arange(round(0.03 * SR)) / SR
    envelope = np.exp(-click_t / 0.006)
    for bt, bib in zip(beats.times, beats.beat_in_bar, strict=True):
        i = round(bt * SR)
        f, amp = (1760.0, 0.7) if bib == 1 else (1320.0, 0.45)
        seg = amp * envelope * np.sin(2 * np.pi * f * click_t)
        y[i : i + seg.size] += seg[: n - i]
    sf.write(path, y.astype(np.float32), SR, subtype="PCM_16")
    return path
