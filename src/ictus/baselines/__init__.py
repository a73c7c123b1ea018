"""Alternatives to the key-point method, with the same estimator interface: uniform spline, GMR, DBA, mean."""

from ictus.baselines._base import interior_knot_count
from ictus.baselines.dba import DBAGeneraliser, DBAResult, dba
from ictus.baselines.gmr import GMRGeneraliser, gmr_condition, time_features
from ictus.baselines.mean import MeanGeneraliser
from ictus.baselines.uniform_spline import UniformSplineGeneraliser

__all__ = [
    "DBAGeneraliser",
    "DBAResult",
    "GMRGeneraliser",
    "MeanGeneraliser",
    "UniformSplineGeneraliser",
    "dba",
    "gmr_condition",
    "interior_knot_count",
    "time_features",
]
