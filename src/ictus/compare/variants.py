"""Improvements of the key-point method tried in the benchmark, each a configured :class:`KeypointGeneraliser`.

``keypoint_retimed`` is ``KeypointGeneraliser(retime=True)``: the DTW-aligned cycles are moved from the reference
cycle's own timing to the population's mean timing before the spline fit (:func:`ictus.learn.dtw.mean_path_time`,
:func:`ictus.learn.dtw.retime`). The logic lives in :mod:`ictus.learn` only; an earlier copy here (re-timing the
warped mean by the pooled DTW path times) was measured against it and removed (``docs/benchmark.md``).
"""

from __future__ import annotations

from typing import Any

from ictus.errors import ParameterError

__all__ = ["VARIANTS", "make_variant"]

#: variant name → the KeypointGeneraliser options that define it
VARIANTS: dict[str, dict[str, Any]] = {"keypoint_retimed": {"retime": True}}


def make_variant(name: str, *, periodic: bool = True, random_state: Any = None) -> Any:
    """The unfitted :class:`~ictus.learn.generaliser.KeypointGeneraliser` of variant ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`VARIANTS`.
    periodic : bool
        Periodic (conducting) or open (LASA) spline.
    random_state : None, int or numpy Generator
        Seed of the DPGMM; with the key-point method's seed the stages before DTW are identical to its fit.

    Returns
    -------
    KeypointGeneraliser

    Raises
    ------
    ParameterError
        Unknown variant.
    """
    from ictus.learn.generaliser import KeypointGeneraliser

    if name not in VARIANTS:
        raise ParameterError(f"unknown key-point variant {name!r}; known: {', '.join(VARIANTS)}")
    return KeypointGeneraliser(periodic=periodic, random_state=random_state, **VARIANTS[name])
