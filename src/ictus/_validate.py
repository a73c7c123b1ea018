"""Small checks shared by the data objects and the library's entry points.

Each raises the specific :mod:`ictus.errors` class with a message that says what was expected.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ictus.errors import DataError, ParameterError


def as_float_array(
    value: Any,
    name: str,
    *,
    ndim: int | None = None,
    shape: tuple[int | None, ...] | None = None,
    allow_nan: bool = False,
    allow_empty: bool = False,
) -> np.ndarray:
    """Return ``value`` as a float64 array after checking its dimensions, shape and finiteness.

    ``shape`` entries that are ``None`` match any length. NaN is allowed only with ``allow_nan``
    (marker drop-outs); infinities never are.
    """
    if np.iscomplexobj(value):
        raise DataError(f"{name} must be real numbers, got complex values")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise DataError(f"{name} must be numeric, got {type(value).__name__}: {exc}") from None
    if shape is not None:
        ndim = len(shape)
    if ndim is not None and arr.ndim != ndim:
        raise DataError(f"{name} must have {ndim} dimensions, got shape {arr.shape}")
    if shape is not None:
        for axis, (want, got) in enumerate(zip(shape, arr.shape, strict=True)):
            if want is not None and want != got:
                raise DataError(f"{name} must have length {want} on axis {axis}, got shape {arr.shape}")
    if not allow_empty and arr.size == 0:
        raise DataError(f"{name} is empty (shape {arr.shape})")
    if np.isinf(arr).any():
        raise DataError(f"{name} contains infinite values")
    if not allow_nan and np.isnan(arr).any():
        n_bad = int(np.isnan(arr).sum())
        raise DataError(f"{name} contains {n_bad} NaN value(s); fill or drop them first")
    return arr


def positive_float(value: Any, name: str) -> float:
    """Return ``value`` as a float, requiring it to be finite and > 0."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(out) or out <= 0:
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    return out


def finite_float(value: Any, name: str, *, minimum: float | None = None) -> float:
    """Return ``value`` as a finite float (``>= minimum`` when given); strings, booleans and arrays are refused.

    Examples
    --------
    >>> finite_float(0.25, "lag", minimum=0)
    0.25
    >>> finite_float("x", "lag")
    Traceback (most recent call last):
    ...
    ictus.errors.ParameterError: lag must be a number, got 'x'
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    out = float(value)
    if not np.isfinite(out):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    if minimum is not None and out < minimum:
        raise ParameterError(f"{name} must be >= {minimum:g}, got {value!r}")
    return out


def positive_int(value: Any, name: str, *, minimum: int = 1, maximum: int | None = None) -> int:
    """Return ``value`` as an int, requiring ``minimum <= value`` (and ``value <= maximum`` when given)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ParameterError(f"{name} must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ParameterError(f"{name} must be at most {maximum}, got {value}")
    return int(value)


#: Most beats in a bar any ictus object accepts (the conducted meters are 2, 3 and 4; LASA shapes use 1).
MAX_METER = 16


def strictly_increasing(arr: np.ndarray, name: str) -> None:
    """Raise :class:`DataError` unless the 1-D ``arr`` is strictly increasing."""
    if arr.size > 1:
        steps = np.diff(arr)
        if (steps <= 0).any():
            i = int(np.argmax(steps <= 0))
            raise DataError(
                f"{name} must be strictly increasing; element {i + 1} ({arr[i + 1]:g}) "
                f"does not exceed element {i} ({arr[i]:g})"
            )


def check_random_state(seed: Any) -> np.random.Generator:
    """Turn ``None``, an int or a Generator into a :class:`numpy.random.Generator`."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed < 0:
        raise ParameterError(f"random_state must be a seed >= 0, got {seed!r}")
    if seed is None or (isinstance(seed, int | np.integer) and not isinstance(seed, bool)):
        return np.random.default_rng(seed)
    raise ParameterError(f"random_state must be None, an int or a numpy Generator, got {seed!r}")


def seed_int(rng: np.random.Generator) -> int:
    """Draw an int seed from ``rng`` for libraries that want an int (scikit-learn, hmmlearn)."""
    return int(rng.integers(0, 2**31 - 1))


def beats_per_bar(value: Any, name: str = "meter") -> int:
    """Beats per bar of a time signature (:func:`ictus.meter.parse_meter`): ``"3/4"`` → 3, ``"6/8"`` → 2, 4 → 4.

    Examples
    --------
    >>> beats_per_bar("3/4"), beats_per_bar("6/8"), beats_per_bar(4), beats_per_bar(" 2 ")
    (3, 2, 4, 2)
    """
    from ictus.meter import parse_meter

    if isinstance(value, np.integer):
        value = int(value)
    return parse_meter(value, name=name).beats
