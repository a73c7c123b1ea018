"""Exceptions and warnings raised by ictus.

Every error a user can cause is an :class:`IctusError`; its message names the thing, its value and the fix,
so the command line can print it as one line (exit code 2) without a traceback.
"""

from __future__ import annotations


class IctusError(Exception):
    """Base class of every error ictus raises on purpose."""


class ParameterError(IctusError, ValueError):
    """A parameter has a value ictus cannot use (wrong range, wrong type, inconsistent with another)."""


class DataError(IctusError, ValueError):
    """Input data are unusable: wrong shape, NaN where not allowed, too few bars, non-increasing times …"""


class FormatError(IctusError, ValueError):
    """A file is not in the format it claims, is truncated or corrupt, or comes from a newer schema."""


class NotFittedError(IctusError, AttributeError):
    """An estimator was used before :meth:`fit`."""


class IctusWarning(UserWarning):
    """Base class of ictus's warnings."""


class ConvergenceWarning(IctusWarning):
    """An iterative fit (DPGMM, Baum–Welch, DBA) stopped before converging."""


class QualityWarning(IctusWarning):
    """The data are usable but suspicious (outlier cycles, long gaps, low beat-tracking confidence)."""
