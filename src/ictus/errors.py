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


def _not_fitted_error() -> type:
    # scikit-learn's NotFittedError is a base so that `except sklearn.exceptions.NotFittedError` and
    # `sklearn.utils.validation.check_is_fitted` users catch ictus's too; it is built on first use (PEP 562)
    # because importing scikit-learn costs ~0.7 s that `ictus --help` and the readers must not pay
    from sklearn.exceptions import NotFittedError as SkNotFittedError

    class NotFittedError(IctusError, SkNotFittedError):
        """An estimator was used before :meth:`fit` (also a scikit-learn ``NotFittedError``)."""

    NotFittedError.__module__ = __name__
    NotFittedError.__qualname__ = "NotFittedError"
    return NotFittedError


def __getattr__(name: str) -> type:
    if name == "NotFittedError":
        cls = _not_fitted_error()
        globals()["NotFittedError"] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class IctusWarning(UserWarning):
    """Base class of ictus's warnings."""


class ConvergenceWarning(IctusWarning):
    """An iterative fit (DPGMM, Baum–Welch, DBA) stopped before converging."""


class QualityWarning(IctusWarning):
    """The data are usable but suspicious (outlier cycles, long gaps, low beat-tracking confidence)."""
