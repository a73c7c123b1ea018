"""Preprocessing (paper §3.2): coronal-plane projection, derivative filter, bar segmentation, normalisation.

>>> from ictus.preprocess import preprocess
"""

from ictus.preprocess.derivative import derivative, frequency_response, window_length
from ictus.preprocess.gaps import fill_gaps
from ictus.preprocess.normalise import cycle_mean, detrend_parts, detrend_scale, normalise
from ictus.preprocess.pipeline import Cycles, extract_cycles, preprocess
from ictus.preprocess.plane import coronal_frame, hand_centre, plane_coordinates, project
from ictus.preprocess.segment import bar_lines, segment

__all__ = [
    "Cycles",
    "bar_lines",
    "coronal_frame",
    "cycle_mean",
    "derivative",
    "detrend_parts",
    "detrend_scale",
    "extract_cycles",
    "fill_gaps",
    "frequency_response",
    "hand_centre",
    "normalise",
    "plane_coordinates",
    "preprocess",
    "project",
    "segment",
    "window_length",
]

from ictus._callable import make_callable

make_callable(
    __name__, "ictus.preprocess.pipeline", "preprocess"
)  # ictus.preprocess(...) is ictus.preprocess.preprocess(...)
