"""Alternatives to the key-point method, with the same estimator interface: uniform spline, GMR, DBA, mean, ProMP,
rhythmic DMP."""

from ictus.baselines._base import interior_knot_count
from ictus.baselines.dba import DBAGeneraliser, DBAResult, dba
from ictus.baselines.dmp import DMPGeneraliser, discrete_dmp, rhythmic_dmp
from ictus.baselines.gmr import GMRGeneraliser, gmr_condition, time_features
from ictus.baselines.mean import MeanGeneraliser
from ictus.baselines.promp import ProMPGeneraliser, promp_basis, promp_weights
from ictus.baselines.uniform_spline import UniformSplineGeneraliser

__all__ = [
    "DBAGeneraliser",
    "DBAResult",
    "DMPGeneraliser",
    "GMRGeneraliser",
    "MeanGeneraliser",
    "ProMPGeneraliser",
    "UniformSplineGeneraliser",
    "dba",
    "discrete_dmp",
    "gmr_condition",
    "interior_knot_count",
    "promp_basis",
    "promp_weights",
    "rhythmic_dmp",
    "time_features",
]
