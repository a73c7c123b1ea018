"""Outlier cycles: a robust distance of every cycle to the median cycle after DTW alignment (paper §5).

The paper's generalisation averages the cycles, so a few odd ones (a hesitation, a cough, a marker swap) pull
the result; this finds them with a median/MAD rule, reports them and drops them on request.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.data import Gestures
from ictus.errors import DataError, ParameterError

logger = logging.getLogger(__name__)

#: robust z-score above which a cycle is an outlier (Iglewicz & Hoaglin's 3.5)
DEFAULT_THRESHOLD = 3.5
_MAD_TO_SIGMA = 0.6745  # MAD of a standard normal distribution


@dataclass(frozen=True, eq=False)
class OutlierReport:
    """Distances of the cycles to the median cycle and which of them are outliers.

    Attributes
    ----------
    distances : array, shape (n_cycles,)
        RMS distance of each (aligned) cycle to the median cycle, in units of each channel's spread.
    scores : array, shape (n_cycles,)
        Robust z-scores ``0.6745 (d - median(d)) / MAD(d)``.
    threshold : float
        Score above which a cycle is an outlier.
    outliers : array of int
        Indices (into the gestures' cycles) of the outliers, most outlying first.
    bars : array of int
        The source-recording bars of the outliers (``gestures.bars[outliers]``).
    aligned : bool
        Whether cycles were aligned to the median by DTW before measuring (else plain Euclidean).
    """

    distances: np.ndarray
    scores: np.ndarray
    threshold: float
    outliers: np.ndarray
    bars: np.ndarray
    aligned: bool

    @property
    def n_outliers(self) -> int:
        return int(self.outliers.size)

    def summary(self) -> str:
        """One line for logs and the command line."""
        how = "after DTW alignment" if self.aligned else "without alignment"
        if not self.n_outliers:
            return f"no outlier cycles among {self.distances.size} (robust z > {self.threshold:g}, {how})"
        listed = ", ".join(
            f"bar {b} (z={self.scores[i]:.1f})" for b, i in zip(self.bars, self.outliers, strict=True)
        )
        return f"{self.n_outliers} outlier cycle(s) of {self.distances.size} ({how}): {listed}"


def _standardise(data: np.ndarray) -> np.ndarray:
    spread = data.reshape(-1, data.shape[-1]).std(axis=0)
    spread[spread <= 0] = 1.0
    return data / spread


def cycle_distances(
    data: np.ndarray,
    *,
    align: bool = True,
    window: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> np.ndarray:
    """Distance of every cycle to the per-sample median cycle.

    Each channel is first divided by its standard deviation over all cycles and samples, so positions (m) and
    velocities (m/s) weigh the same. With ``align``, each cycle is warped onto the median cycle by DTW
    (:func:`ictus.learn.dtw.warp_to_reference`, falling back to no alignment if that module is missing),
    so a cycle that is only early or late is not an outlier; its shape is what counts.

    Parameters
    ----------
    data : array, shape (n_cycles, n_samples, n_dims)
        The cycles (``Gestures.data``).
    align : bool
        Align by DTW first.
    window : int, optional
        DTW Sakoe–Chiba band in samples (default: a tenth of a cycle).
    progress : callable, optional
        ``progress(description, completed, total)`` per cycle while aligning.

    Returns
    -------
    array, shape (n_cycles,)
        ``sqrt(mean_n ||x_c[n] - median[n]||²)`` in standardised units.
    """
    data = as_float_array(data, "cycles", ndim=3)
    z = _standardise(data)
    median = np.median(z, axis=0)
    if align:
        try:
            from ictus.learn.dtw import warp_to_reference
        except ImportError:  # pragma: no cover - the learn package ships with ictus
            logger.info("ictus.learn.dtw unavailable; measuring outliers without alignment")
        else:
            band = max(1, z.shape[1] // 10) if window is None else window
            z, _ = warp_to_reference(z, median, window=band, progress=progress)
    return np.sqrt(np.mean(np.sum((z - median) ** 2, axis=-1), axis=-1))


def robust_scores(distances: np.ndarray) -> np.ndarray:
    """Robust z-scores ``0.6745 (d - median) / MAD`` (0 for every cycle when all distances are equal)."""
    d = as_float_array(distances, "distances", ndim=1)
    centre = float(np.median(d))
    mad = float(np.median(np.abs(d - centre)))
    floor = 1e-9 * max(centre, 1e-12)
    if mad <= floor:
        # more than half the cycles are identical: only a cycle that differs from them is an outlier
        return np.where(d - centre > floor, np.inf, np.where(d - centre < -floor, -np.inf, 0.0))
    return _MAD_TO_SIGMA * (d - centre) / mad


def find_outliers(
    gestures: Gestures,
    *,
    threshold: float = DEFAULT_THRESHOLD,
    align: bool = True,
    window: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> OutlierReport:
    """Find the cycles whose distance to the median cycle is unusually large.

    A cycle is an outlier when its robust z-score exceeds ``threshold`` (one-sided: only cycles far from
    the median count). Median and MAD are not pulled by the outliers themselves, unlike a mean and a
    standard deviation.

    Parameters
    ----------
    gestures : Gestures
        Preprocessed cycles.
    threshold : float
        Robust z-score limit (default 3.5).
    align, window, progress
        As in :func:`cycle_distances`.

    Returns
    -------
    OutlierReport

    Examples
    --------
    >>> import numpy as np
    >>> from ictus.data import Gestures, CHANNELS_2D
    >>> t = np.arange(50) / 50 * 2.0
    >>> base = np.stack([np.sin(np.pi * t), np.cos(np.pi * t)] * 2, axis=-1)
    >>> rng = np.random.default_rng(0)
    >>> data = base + 0.01 * rng.standard_normal((12, 50, 4))
    >>> data[5] *= 0.3
    >>> g = Gestures(data=data, t=t, channels=CHANNELS_2D, bars=np.arange(12), bar_duration=2.0)
    >>> find_outliers(g).bars.tolist()
    [5]
    """
    threshold = positive_float(threshold, "threshold")
    if not isinstance(gestures, Gestures):
        raise ParameterError(f"find_outliers needs Gestures, got {type(gestures).__name__}")
    distances = cycle_distances(gestures.data, align=align, window=window, progress=progress)
    scores = robust_scores(distances)
    flagged = np.flatnonzero(scores > threshold)
    flagged = flagged[np.argsort(-scores[flagged], kind="stable")]
    report = OutlierReport(
        distances=distances,
        scores=scores,
        threshold=threshold,
        outliers=flagged.astype(np.int64),
        bars=np.asarray(gestures.bars)[flagged].astype(np.int64),
        aligned=bool(align),
    )
    logger.info(report.summary())
    return report


def outlier_metadata(report: OutlierReport, *, dropped: bool) -> dict:
    """The report as JSON-ready provenance for ``Gestures.metadata["outliers"]``.

    Returns
    -------
    dict
        ``threshold``, ``aligned``, ``dropped`` (whether the flagged cycles were removed), ``scores``
        ``{bar: robust z}`` of every flagged bar (most outlying first) and ``median_distance`` (standardised
        units).
    """
    return {
        "method": "robust z of the RMS distance to the median cycle"
        + (" after DTW alignment" if report.aligned else ""),
        "threshold": float(report.threshold),
        "aligned": bool(report.aligned),
        "dropped": bool(dropped),
        "scores": {
            str(int(b)): round(float(report.scores[i]), 3)
            for b, i in zip(report.bars, report.outliers, strict=True)
        },
        "median_distance": float(np.median(report.distances)),
    }


def flag_outliers(
    gestures: Gestures, report: OutlierReport | None = None, **kwargs
) -> tuple[Gestures, OutlierReport]:
    """Record the outlier report in the metadata without removing anything.

    ``report`` defaults to :func:`find_outliers` ``(gestures, **kwargs)``; the returned gestures have the same
    cycles and ``metadata["outliers"]`` (see :func:`outlier_metadata`, ``dropped`` False).
    """
    if report is None:
        report = find_outliers(gestures, **kwargs)
    _check_report(gestures, report)
    metadata = dict(gestures.metadata)
    metadata["outliers"] = outlier_metadata(report, dropped=False)
    return gestures.replace(metadata=metadata), report


def _check_report(gestures: Gestures, report: OutlierReport) -> None:
    if report.distances.size != gestures.n_cycles or not np.array_equal(
        report.bars, np.asarray(gestures.bars)[report.outliers]
    ):
        raise DataError(
            f"the outlier report covers {report.distances.size} cycles but the gestures have {gestures.n_cycles}"
            " (or other bars); find the outliers of these gestures"
        )


def drop_outliers(
    gestures: Gestures, report: OutlierReport | None = None, **kwargs
) -> tuple[Gestures, OutlierReport]:
    """Remove the outlier cycles; returns the kept gestures and the report.

    ``report`` defaults to :func:`find_outliers` ``(gestures, **kwargs)``. Provenance: the dropped bars are
    recorded in ``metadata["outlier_bars"]`` (sorted), the report in ``metadata["outliers"]``
    (:func:`outlier_metadata`, ``dropped`` True), and, when the gestures come from
    :func:`~ictus.preprocess.preprocess`, each dropped bar joins ``metadata["preprocess"]["excluded_bars"]``
    with the reason ``"outlier"``.

    Raises
    ------
    DataError
        If fewer than 3 cycles would remain, or the report does not belong to these gestures.
    """
    if report is None:
        report = find_outliers(gestures, **kwargs)
    _check_report(gestures, report)
    keep = np.setdiff1d(np.arange(gestures.n_cycles), report.outliers)
    if keep.size < 3:
        raise DataError(
            f"dropping {report.n_outliers} outlier cycles would leave {keep.size}; at least 3 are needed "
            "(raise the threshold or record more bars)"
        )
    metadata = dict(gestures.metadata)
    metadata["outlier_bars"] = sorted(int(b) for b in report.bars)
    metadata["outliers"] = outlier_metadata(report, dropped=True)
    pre = metadata.get("preprocess")
    if isinstance(pre, dict):
        pre = dict(pre)
        excluded = {str(k): v for k, v in dict(pre.get("excluded_bars", {})).items()}
        excluded.update({str(int(b)): "outlier" for b in report.bars})
        pre["excluded_bars"] = dict(sorted(excluded.items(), key=lambda kv: int(kv[0])))
        means = pre.get("cycle_means")
        if means is not None and len(means) == gestures.n_cycles:
            pre["cycle_means"] = [means[int(i)] for i in keep]
        metadata["preprocess"] = pre
    kept = gestures.replace(data=gestures.data[keep], bars=gestures.bars[keep], metadata=metadata)
    return kept, report
