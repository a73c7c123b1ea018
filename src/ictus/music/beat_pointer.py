"""A forward beat-pointer filter: a hidden Markov model over (beat period, position within the beat), run
frame by frame on the live onset strength and read *before* each frame's onset is seen, to predict the next beat.

The state space is Krebs, Böck & Widmer's (2015, "An efficient state-space model for joint tempo and meter
tracking", ISMIR) restricted to one beat: for every beat period ``P`` (whole frames, one per tempo) the positions
``0 … P − 1``; the pointer moves one position per frame, and the tempo may change only when it wraps (at a beat
boundary), with ``exp(−λ |P'/P − 1|)`` plus a small chance of a jump anywhere (weighted by the tempo prior). The
observation is the onset strength scaled by its running maximum: a frame with an onset is likely in the first
``1/obs_lambda`` of a beat and unlikely elsewhere. Only the forward (filtering) recursion runs, so nothing looks
ahead. It is the live default (``LiveBeatTracker(method="pointer")``); docs/live.md compares it with the other
phase trackers.
"""

from __future__ import annotations

import numpy as np

from ictus.errors import ParameterError
from ictus.music.tempo import TempoPrior


class BeatPointerFilter:
    """Forward filter over (beat period, position in the beat).

    Parameters
    ----------
    fps : float
        Onset frames per second.
    min_bpm, max_bpm : float
        Tempo range (BPM): one tempo state per whole-frame period in it.
    prior : TempoPrior, optional
        Initial tempo distribution, and the distribution of a tempo jump.
    obs_lambda : float
        The first ``1/obs_lambda`` of every beat (at least one position) is where onsets are expected.
    obs_power : float
        The observation is ``min(1, onset / running maximum) ** obs_power``.
    tempo_lambda : float
        Tempo change at a beat boundary: ``exp(−tempo_lambda · |P'/P − 1|)`` (Krebs et al.'s λ).
    jump : float
        Probability, at each beat boundary, of a jump to any tempo (drawn from the prior): sudden changes.
    floor : float
        Least observation (``floor + (1 − floor) · x``): a beat with no onset (a rest, silence between clicks)
        is unlikely, not impossible.

    Examples
    --------
    >>> f = BeatPointerFilter(fps=86.13)
    >>> f.predict()  # before any onset: some period and a number of frames to the next beat
    (..., ...)
    >>> f.update(0.0, 1.0)
    """

    def __init__(
        self,
        *,
        fps: float,
        min_bpm: float = 40.0,
        max_bpm: float = 200.0,
        prior: TempoPrior | None = None,
        obs_lambda: float = 32.0,
        obs_power: float = 3.0,
        tempo_lambda: float = 60.0,
        jump: float = 1e-3,
        floor: float = 0.01,
    ) -> None:
        if not (0 < min_bpm < max_bpm):
            raise ParameterError(f"need 0 < min_bpm < max_bpm, got {min_bpm!r}, {max_bpm!r}")
        if not (obs_lambda > 1 and obs_power > 0 and tempo_lambda >= 0 and 0 <= jump < 1 and 0 <= floor < 1):
            raise ParameterError(
                "need obs_lambda > 1, obs_power > 0, tempo_lambda >= 0, 0 <= jump < 1 and 0 <= floor < 1, got "
                f"{obs_lambda!r}, {obs_power!r}, {tempo_lambda!r}, {jump!r}, {floor!r}"
            )
        prior = TempoPrior() if prior is None else prior
        self.fps = float(fps)
        # [frames/s] * [60 s/min] / [beats/min] = frames per beat
        self.periods = np.arange(int(np.floor(60 * fps / max_bpm)), int(np.ceil(60 * fps / min_bpm)) + 1)
        p = self.periods
        self.offsets = np.concatenate([[0], np.cumsum(p)[:-1]])  # first state of each period
        self.n_states = int(p.sum())
        self.tempo_of = np.repeat(np.arange(p.size), p)  # tempo index of each state
        position = np.arange(self.n_states) - self.offsets[self.tempo_of]
        self._src = np.arange(self.n_states) - 1  # a state's mass comes from the position before it …
        self._src[self.offsets] = 0  # … except at a beat boundary (filled by the tempo transition)
        self._ends = self.offsets + p - 1
        self._beat = (position < np.maximum(1.0, p[self.tempo_of] / obs_lambda)).astype(float)
        self._obs_lambda = float(obs_lambda)
        self._obs_power = float(obs_power)
        self._floor = float(floor)
        # frames from a state to the next beat boundary (0: this frame is a beat)
        self._to_beat = np.where(position == 0, 0, p[self.tempo_of] - position)
        prior_w = np.exp(prior.log_pdf(60 * fps / p))
        prior_w /= prior_w.sum()
        trans = np.exp(-tempo_lambda * np.abs(p[None, :] / p[:, None] - 1))
        trans /= trans.sum(axis=1, keepdims=True)
        self._trans = (1 - jump) * trans + jump * prior_w[None, :]
        init = prior_w[self.tempo_of] / p[self.tempo_of]
        self._alpha = init / init.sum()
        self._pred: np.ndarray | None = None

    def predict(self, *, local: int = 2) -> tuple[int, int]:
        """Advance one frame (before its onset is seen): the most likely period (frames) and the number of
        frames to the next beat (0: this frame), the latter among the positions of the ``local`` tempi either
        side of the most likely one (a mixture of tempi would otherwise pull the prediction early)."""
        a = self._alpha
        new = a[self._src]
        new[self.offsets] = a[self._ends] @ self._trans
        self._pred = new
        k = int(np.argmax(np.add.reduceat(new, self.offsets)))
        lo = int(self.offsets[max(k - local, 0)])
        j = min(k + local, self.periods.size - 1)
        hi = int(self.offsets[j] + self.periods[j])
        hist = np.bincount(self._to_beat[lo:hi], weights=new[lo:hi])
        return int(self.periods[k]), int(np.argmax(hist))

    def update(self, onset: float, norm: float) -> None:
        """Weigh the predicted state by this frame's onset (``onset / norm``, clipped to 1)."""
        if self._pred is None:
            self.predict()
        x = min(1.0, onset / max(norm, 1e-12)) ** self._obs_power
        x = self._floor + (1.0 - self._floor) * x
        off = (1.0 - x) / (self._obs_lambda - 1.0)
        new = self._pred * (off + (x - off) * self._beat)
        s = float(new.sum())
        self._alpha = new / s if s > 0 else np.full(self.n_states, 1.0 / self.n_states)
        self._pred = None
