"""Local tempo of music at the conducting beat level: a tempo salience over time and its best smooth path.

Salience combines the onset envelope's local autocorrelation (peaks at the beat period and its multiples)
with its local Fourier magnitude (peaks at the beat rate and its multiples): their product peaks at the
beat rate itself, which removes most octave ambiguity. A log-normal prior centred in the conducting range
and a Viterbi path with small tempo steps settle the rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ictus.errors import ParameterError


@dataclass(frozen=True)
class TempoPrior:
    """Log-normal prior over the beat tempo.

    Parameters
    ----------
    centre_bpm : float
        Most likely tempo in BPM (default 90: the geometric middle of the conducting range 40–200).
    width_octaves : float
        Standard deviation in octaves (default 0.6: 170 BPM is 1.5 σ away, so music a conductor would beat
        "in 2" is beaten at its half unless the salience clearly says otherwise; 60–130 BPM is nearly flat).
    weight : float
        Weight of the log-prior against the log-salience (0 ignores the prior).
    """

    centre_bpm: float = 90.0
    width_octaves: float = 0.6
    weight: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.centre_bpm) and self.centre_bpm > 0):
            raise ParameterError(f"prior centre_bpm must be a positive BPM, got {self.centre_bpm!r}")
        if not (np.isfinite(self.width_octaves) and self.width_octaves > 0):
            raise ParameterError(f"prior width_octaves must be > 0, got {self.width_octaves!r}")
        if not (np.isfinite(self.weight) and self.weight >= 0):
            raise ParameterError(f"prior weight must be >= 0, got {self.weight!r}")

    def log_pdf(self, bpm: np.ndarray) -> np.ndarray:
        """Unnormalised log prior at ``bpm`` (shape preserved)."""
        z = np.log2(np.asarray(bpm, dtype=float) / self.centre_bpm) / self.width_octaves
        return -0.5 * self.weight * z * z


@dataclass(frozen=True, eq=False)
class TempoSalience:
    """Tempo salience over time.

    Parameters
    ----------
    times : array, shape (n_windows,)
        Window centres in seconds.
    bpm : array, shape (n_bpm,)
        Log-spaced tempo grid in BPM.
    salience : array, shape (n_windows, n_bpm)
        Combined autocorrelation × Fourier salience in [0, 1] (1 = the strongest tempo in the window).
    acf : array, shape (n_windows, n_bpm)
        Normalised autocorrelation at each tempo's period (pulse clarity, in [-1, 1]).
    """

    times: np.ndarray
    bpm: np.ndarray
    salience: np.ndarray
    acf: np.ndarray


def tempo_salience(
    onset_envelope: np.ndarray,
    *,
    fps: float,
    min_bpm: float = 40.0,
    max_bpm: float = 200.0,
    win_s: float = 8.0,
    step_s: float = 0.5,
    bins_per_octave: int = 36,
) -> TempoSalience:
    """Local tempo salience of an onset envelope.

    Parameters
    ----------
    onset_envelope : array, shape (n_frames,)
        Onset strength per frame.
    fps : float
        Frames per second of the envelope.
    min_bpm, max_bpm : float
        Tempo range in BPM.
    win_s, step_s : float
        Analysis window length and step in seconds (the window is shortened for short clips).
    bins_per_octave : int
        Resolution of the log-spaced tempo grid.

    Returns
    -------
    TempoSalience
    """
    o = np.asarray(onset_envelope, dtype=np.float64)
    n = o.size
    n_oct = np.log2(max_bpm / min_bpm)
    n_bpm = int(np.ceil(n_oct * bins_per_octave)) + 1
    bpm = min_bpm * 2.0 ** (np.arange(n_bpm) / bins_per_octave)
    bpm = bpm[bpm <= max_bpm * 1.0001]
    period = 60.0 * fps / bpm  # [frames/s] * [60 s/min] / [beats/min] = frames per beat
    win = round(win_s * fps)
    win = max(8, min(win, n))
    step = max(1, round(step_s * fps))
    centres = np.arange(0, n, step)
    half = win // 2
    padded = np.pad(o, (half, win - half), mode="constant")
    idx = centres[:, None] + np.arange(win)[None, :]
    seg = padded[idx]
    seg = seg - seg.mean(axis=1, keepdims=True)
    seg *= np.hanning(win)[None, :]
    # autocorrelation by FFT, normalised at lag 0
    n_fft = 1 << int(np.ceil(np.log2(2 * win)))
    spec = np.fft.rfft(seg, n=n_fft, axis=1)
    acf = np.fft.irfft(np.abs(spec) ** 2, n=n_fft, axis=1)[:, :win]
    acf /= np.maximum(acf[:, :1], 1e-12)
    # bias-correct for the shrinking overlap at long lags
    lags = np.arange(win)
    overlap = np.correlate(np.hanning(win), np.hanning(win), mode="full")[win - 1 :]
    acf = acf * (overlap[0] / np.maximum(overlap, overlap[0] * 0.05))[None, :]
    acf_at = _interp_rows(acf, lags, period)
    # Fourier magnitude at each tempo's beat rate
    freqs = bpm / 60.0 / fps  # cycles per frame
    basis = np.exp(-2j * np.pi * freqs[:, None] * np.arange(win)[None, :])
    mag = np.abs(seg @ basis.T)
    mag /= np.maximum(mag.max(axis=1, keepdims=True), 1e-12)
    sal = np.clip(acf_at, 0.0, None) * mag
    sal /= np.maximum(sal.max(axis=1, keepdims=True), 1e-12)
    return TempoSalience(times=centres / fps, bpm=bpm, salience=sal, acf=acf_at)


def refine_path(
    sal: TempoSalience, path: np.ndarray, *, smooth_s: float = 3.0, scale: np.ndarray | None = None
) -> np.ndarray:
    """Sub-bin tempo along a Viterbi path: parabolic peak interpolation of the salience, then smoothing.

    Parameters
    ----------
    sal : TempoSalience
    path : array of int, shape (n_windows,)
        Indices into ``sal.bpm`` (from :func:`viterbi_tempo`).
    smooth_s : float
        Length of the centred moving average of log-tempo, in seconds.
    scale : array, shape (n_windows,), optional
        Factor applied to each window's tempo before smoothing (an octave decision per section: 2 or 0.5).

    Returns
    -------
    array, shape (n_windows,)
        Tempo in BPM per window.
    """
    n_w, n_b = sal.salience.shape
    rows = np.arange(n_w)
    i = np.clip(path, 1, n_b - 2)
    a, b, c = sal.salience[rows, i - 1], sal.salience[rows, i], sal.salience[rows, i + 1]
    denom = a - 2 * b + c
    shift = np.where(denom < 0, 0.5 * (a - c) / np.where(denom < 0, denom, -1.0), 0.0)
    shift = np.where((path == i) & (np.abs(shift) <= 0.5), shift, 0.0)
    log_bpm = np.log(sal.bpm[0]) + (path + shift) * np.log(sal.bpm[1] / sal.bpm[0])
    if scale is not None:
        log_bpm = log_bpm + np.log(scale)
    step_s = float(np.median(np.diff(sal.times))) if n_w > 1 else 1.0
    k = round(smooth_s / step_s)
    if k > 1 and n_w > 1:
        k = min(k, n_w)
        pad = k // 2
        padded = np.pad(log_bpm, (pad, k - 1 - pad), mode="edge")
        csum = np.concatenate([[0.0], np.cumsum(padded)])
        log_bpm = (csum[k:] - csum[:-k]) / k
    return np.exp(log_bpm)


def _interp_rows(values: np.ndarray, x: np.ndarray, xq: np.ndarray) -> np.ndarray:
    """Linear interpolation of each row of ``values`` (sampled at integer ``x``) at ``xq``."""
    xq = np.clip(xq, x[0], x[-1])
    lo = np.floor(xq).astype(int)
    hi = np.minimum(lo + 1, x[-1])
    frac = xq - lo
    return values[:, lo] * (1 - frac) + values[:, hi] * frac


def viterbi_tempo(
    sal: TempoSalience,
    *,
    prior: TempoPrior | None = None,
    max_change_octaves_per_s: float = 0.08,
    jump_log_p: float = -15.0,
    octave_jump_log_p: float = -40.0,
    floor: float = 1e-3,
) -> np.ndarray:
    """Smoothest strong tempo path through a salience: Viterbi over the log-tempo grid.

    Parameters
    ----------
    sal : TempoSalience
    prior : TempoPrior or None
        Log-normal prior added to every window's log-salience.
    max_change_octaves_per_s : float
        Typical tempo change rate (σ of the Gaussian transition, octaves per second); 0.08 follows a
        90→140 BPM glide over 15 s.
    jump_log_p : float
        Log-probability of a sudden tempo change of any size per step (a subito tempo change, e.g. 80 → 120
        BPM at a section boundary); with only the Gaussian such a step would cost ~100 nats and the path
        would rather sit at the wrong octave for the whole section. −15 (rather than −20) also follows a
        tempo held for only 2–4 s between two changes; GTZAN country is unchanged from −12 to −20 and breaks
        at −9 (the path then follows its syncopation).
    octave_jump_log_p : float
        Log-probability of a sudden change by 0.9–1.1 octave (much less likely than other jumps).
    floor : float
        Added to the salience before the log so that empty windows do not veto a path.

    Returns
    -------
    array, shape (n_windows,)
        Index into ``sal.bpm`` per window.
    """
    log_e = np.log(sal.salience + floor)
    if prior is not None:
        log_e = log_e + prior.log_pdf(sal.bpm)[None, :]
    n_w, n_b = log_e.shape
    step_s = float(np.median(np.diff(sal.times))) if n_w > 1 else 1.0
    bpo = 1.0 / np.log2(sal.bpm[1] / sal.bpm[0]) if n_b > 1 else 1.0
    sigma_bins = max(0.5, max_change_octaves_per_s * step_s * bpo)
    d = np.arange(n_b)[:, None] - np.arange(n_b)[None, :]
    # smooth changes (Gaussian), or a sudden jump anywhere at a fixed cost (a new tempo), except that a jump
    # by about an octave costs far more: sudden doubling is rare in music, and octave flips are the typical
    # tracker error
    jump = np.where(np.abs(np.abs(d) / bpo - 1.0) <= 0.1, octave_jump_log_p, jump_log_p)
    log_t = np.maximum(-0.5 * (d / sigma_bins) ** 2, jump)
    score = log_e[0].copy()
    back = np.zeros((n_w, n_b), dtype=np.int64)
    for w in range(1, n_w):
        cand = score[:, None] + log_t  # from i (rows) to j (cols)
        back[w] = np.argmax(cand, axis=0)
        score = cand[back[w], np.arange(n_b)] + log_e[w]
    path = np.empty(n_w, dtype=np.int64)
    path[-1] = int(np.argmax(score))
    for w in range(n_w - 1, 0, -1):
        path[w - 1] = back[w, path[w]]
    return path


#: A stretch of the tempo path at least this long (s) …
HEMIOLA_MIN_S = 4.0
#: … where the salience at 3:2 or 2:3 of the path is at least this …
HEMIOLA_ALT = 0.95
#: … and at the path itself at most this, is moved to that tempo (see :func:`hemiola_path`). Chosen on the
#: tune part and the tuning-only material (543 versions): it moves two versions of one piece (3/4 strings,
#: 81 → 114 BPM, path at 76), both right, and nothing else; 6 s gives the same; 3 s / 0.9 / 0.8 also moves a
#: ×1.25 version of it wrongly (to 2:3 of its double); 2 s / 0.9 / 0.85 breaks nine right versions.
HEMIOLA_PATH = 0.7


def hemiola_path(
    sal: TempoSalience,
    path: np.ndarray,
    *,
    min_s: float = HEMIOLA_MIN_S,
    alt_min: float = HEMIOLA_ALT,
    path_max: float = HEMIOLA_PATH,
) -> tuple[np.ndarray, list[tuple[float, float, float]]]:
    """Move stretches of the tempo path that sit at 2:3 or 3:2 of a clearly stronger tempo onto it.

    After a sudden change by about 3:2 the Viterbi path can glide to a tempo at 2:3 (or 3:2) of the new one and
    stay there (a smooth step costs less than a jump, and that tempo keeps some salience: every third beat of
    the new tempo is every other beat of the path's). The octave check cannot mend a 3:2 error, so where, for at
    least ``min_s``, the salience at 3/2 or 2/3 of the path is at least ``alt_min`` and at the path at most
    ``path_max``, the path is moved to the stronger tempo (the nearest salience peak within a bin).

    Returns ``(path, moves)``: the new path (indices into ``sal.bpm``) and each move as ``(start_s, end_s,
    factor)``.
    """
    n_w, n_b = sal.salience.shape
    if n_w < 2 or n_b < 3:
        return path, []
    bpo = 1.0 / np.log2(sal.bpm[1] / sal.bpm[0])
    step_s = float(np.median(np.diff(sal.times)))
    rows = np.arange(n_w)
    here = sal.salience[rows, path]
    out = path.copy()
    moves = []
    for factor in (1.5, 1 / 1.5):
        target = np.rint(path + np.log2(factor) * bpo).astype(int)
        valid = (target >= 1) & (target <= n_b - 2)
        t = np.clip(target, 1, n_b - 2)
        near = np.stack([sal.salience[rows, t + d] for d in (-1, 0, 1)])
        alt = np.where(valid, near.max(axis=0), 0.0)
        best = t + np.argmax(near, axis=0) - 1
        cond = (alt >= alt_min) & (here <= path_max)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], cond.astype(int), [0]])))
        for a, b in zip(edges[0::2], edges[1::2], strict=True):
            if (b - a) * step_s >= min_s:
                out[a:b] = best[a:b]
                moves.append((float(sal.times[a]), float(sal.times[b - 1]), float(factor)))
    return out, moves
