"""The key-point family in the benchmark besides the default (``keypoint``), each a configured KeypointGeneraliser.

``paper`` is the paper's exact method; ``hsmm`` the paper's method with explicit state durations (§5);
``keypoint_retimed`` (``method="paper", retime=True``) the earlier improvement alone: the DTW-aligned cycles are moved from the reference
cycle's own timing to the population's mean timing before the spline fit (:func:`ictus.learn.dtw.mean_path_time`,
:func:`ictus.learn.dtw.retime`). The logic lives in :mod:`ictus.learn` only; an earlier copy here (re-timing the
warped mean by the pooled DTW path times) was measured against it and removed (``docs/benchmark.md``).
"""

from __future__ import annotations

from typing import Any

from ictus.errors import ParameterError

__all__ = ["DEFAULT_VARIANTS", "VARIANTS", "make_variant"]

#: variant name → the KeypointGeneraliser options that define it
VARIANTS: dict[str, dict[str, Any]] = {
    "paper": {"method": "paper"},
    "hsmm": {"method": "paper", "duration_model": "hsmm"},
    "keypoint_retimed": {"method": "paper", "retime": True},
    "keypoint_hsmm": {"duration_model": "hsmm"},
    "keypoint_refined": {"refine": 2},
}
#: the benchmark's default rows of the key-point family (the rest run when asked for with ``--methods``)
DEFAULT_VARIANTS = ("paper", "hsmm", "keypoint_retimed")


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

    if not isinstance(name, str) or name not in VARIANTS:
        raise ParameterError(f"unknown key-point variant {name!r}; known: {', '.join(VARIANTS)}")
    return KeypointGeneraliser(periodic=periodic, random_state=random_state, **VARIANTS[name])
