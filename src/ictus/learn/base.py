"""The estimator base every generaliser shares: scikit-learn's conventions, Gestures or arrays in, a gesture out.

``fit(X)`` takes :class:`~ictus.data.Gestures` (or an array with ``bar_duration``), ``predict(t)`` returns the
generalised trajectory at times ``t``, ``score(X)`` is minus a metric of :mod:`ictus.metrics` over held-out cycles.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils._param_validation import InvalidParameterError, validate_parameter_constraints

from ictus._validate import as_float_array, positive_float
from ictus.data import CHANNELS_2D, CHANNELS_3D, Gestures
from ictus.errors import DataError, ParameterError

__all__ = ["SCORE_METRICS", "BaseGeneraliser", "as_gestures", "trajectory_scorer"]

#: metrics of :mod:`ictus.metrics` that :meth:`BaseGeneraliser.score` can use against a held-out cycle
SCORE_METRICS = ("tw_rmse", "shape_rmse", "area")

Progress = Callable[[str, int, int], None] | None


def as_gestures(gestures: Any, *, bar_duration: float | None = None, meter: int | None = None) -> Gestures:
    """Accept :class:`~ictus.data.Gestures` or an array (n_cycles, n_samples, 4 or 6) with ``bar_duration`` (s).

    ``meter`` (beats per bar) labels an array (default 4); for :class:`Gestures` it must match theirs.
    """
    if isinstance(gestures, Gestures):
        if meter is not None and meter != gestures.meter:
            raise ParameterError(
                f"meter={meter} differs from the gestures' own meter {gestures.meter}; drop it"
            )
        return gestures
    data = as_float_array(gestures, "gestures", ndim=3)
    if bar_duration is None:
        raise ParameterError(
            "bar_duration (s) is required when fitting a plain array; or pass ictus Gestures"
        )
    duration = positive_float(bar_duration, "bar_duration")
    channels = {4: CHANNELS_2D, 6: CHANNELS_3D}.get(data.shape[2])
    if channels is None:
        raise DataError(
            f"a gestures array needs 4 or 6 channels (positions then velocities), got {data.shape[2]}"
        )
    n = data.shape[1]
    return Gestures(
        data=data,
        t=np.arange(n) * duration / n,
        channels=channels,
        bars=np.arange(data.shape[0]),
        bar_duration=duration,
        meter=4 if meter is None else meter,
        normalisation="none",
    )


def _metric(name: str) -> Callable[..., float]:
    from ictus import metrics

    if not isinstance(name, str) or name not in SCORE_METRICS:
        raise ParameterError(f"metric must be one of {SCORE_METRICS}, got {name!r}")
    return getattr(metrics, name)


class BaseGeneraliser(BaseEstimator):
    """Base class of the key-point learner and every baseline (scikit-learn's estimator conventions).

    Subclasses set :attr:`method`, :attr:`_parameter_constraints` (checked at the top of :meth:`fit`, so a bad
    value raises :class:`~ictus.errors.ParameterError` before any work) and implement
    ``_fit(gestures, progress)``, which sets ``gesture_`` (a :class:`~ictus.learn.gesture.GeneralisedGesture`)
    and any other learned attribute (names ending in ``_``). ``__init__`` only stores keyword-only
    hyper-parameters, so ``get_params(deep)``, ``set_params``, :func:`sklearn.base.clone` and the short repr come
    from :class:`sklearn.base.BaseEstimator`.

    Attributes
    ----------
    gesture_ : GeneralisedGesture
        The learned gesture.
    fit_seconds_ : float
        Wall-clock seconds of the last :meth:`fit` (the one timing attribute every generaliser has).
    n_cycles_ : int
        Cycles it was fitted on.
    """

    method: ClassVar[str] = "base"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {}

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True  # (n_cycles, n_samples, n_dims)
        tags.target_tags.required = False
        tags.requires_fit = True
        return tags

    def set_params(self, **params: Any) -> BaseGeneraliser:
        """Change hyper-parameters (scikit-learn's); an unknown name raises :class:`ParameterError`."""
        known = self.get_params(deep=False)
        for name in params:
            if name.split("__", 1)[0] not in known:
                raise ParameterError(f"unknown parameter {name!r}; known: {', '.join(known)}")
        super().set_params(**params)
        return self

    def _check_params(self) -> None:
        """Validate every hyper-parameter against :attr:`_parameter_constraints` (ictus's ParameterError)."""
        try:
            validate_parameter_constraints(
                self._parameter_constraints, self.get_params(deep=False), caller_name=type(self).__name__
            )
        except InvalidParameterError as exc:
            raise ParameterError(str(exc)) from None
        for name, constraints in self._parameter_constraints.items():
            value = getattr(self, name)
            # numbers.Integral includes bool: a True where a count is meant is a mistake, not 1
            if isinstance(value, bool | np.bool_) and "boolean" not in constraints:
                raise ParameterError(f"{name} of {type(self).__name__} must be a number, got {value!r}")

    def fit(
        self,
        X: Any,
        y: Any = None,
        *,
        bar_duration: float | None = None,
        meter: int | None = None,
        progress: Progress = None,
    ) -> BaseGeneraliser:
        """Learn the generalised gesture from the cycles ``X``.

        Parameters
        ----------
        X : Gestures or array, shape (n_cycles, n_samples, n_dims)
            Preprocessed cycles (``ictus.preprocess.preprocess``); an array needs ``bar_duration``.
        y : None
            Ignored (scikit-learn's signature).
        bar_duration : float, optional
            Seconds per bar, for an array input.
        meter : int, optional
            Beats per bar of an array input (default 4).
        progress : callable, optional
            ``progress(stage, completed, total)``.

        Returns
        -------
        self
        """
        self._check_params()
        gestures = as_gestures(X, bar_duration=bar_duration, meter=meter)
        start = time.perf_counter()
        self._fit(gestures, progress)
        self.n_cycles_ = gestures.n_cycles
        self.n_features_in_ = gestures.n_dims
        self.bar_duration_ = gestures.bar_duration
        self.fit_seconds_ = time.perf_counter() - start
        return self

    def _fit(self, gestures: Gestures, progress: Progress) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _check_fitted(self) -> None:
        from sklearn.exceptions import NotFittedError as SkNotFittedError
        from sklearn.utils.validation import check_is_fitted

        from ictus.errors import NotFittedError

        try:
            check_is_fitted(self, "gesture_")
        except SkNotFittedError:
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet; call fit(gestures) first"
            ) from None

    def predict(self, t: Any) -> np.ndarray:
        """The generalised trajectory (positions, then velocities) at times ``t`` (s).

        Returns
        -------
        array, shape ``t.shape + (n_dims,)``
        """
        self._check_fitted()
        g = self.gesture_
        return np.concatenate([g.position(t), g.velocity(t)], axis=-1)

    def score(
        self, X: Any, y: Any = None, *, bar_duration: float | None = None, metric: str = "tw_rmse"
    ) -> float:
        """Minus the mean ``metric`` between the learned positions and every held-out cycle of ``X``.

        Higher is better (scikit-learn's convention), so ``GridSearchCV`` over cycles picks the
        hyper-parameters whose gesture is closest to cycles it has not seen. ``metric`` is one of
        :data:`SCORE_METRICS` (:func:`ictus.metrics.tw_rmse` by default: shape after DTW alignment, the
        leave-one-out error of the LASA benchmark). The learned gesture is sampled on the cycles' own time axis.

        Returns
        -------
        float
            ``-mean_m metric(gesture.position(t), X[m] positions)`` in metres (m² for ``area``).
        """
        self._check_fitted()
        fn = _metric(metric)
        g = as_gestures(X, bar_duration=bar_duration)
        if g.n_dims != self.gesture_.n_dims:
            raise DataError(f"gestures have {g.n_dims} channels, the model {self.gesture_.n_dims}")
        periodic = bool(self.gesture_.periodic)
        est = self.gesture_.position(g.t)
        kwargs = {"periodic": periodic} if metric == "area" else {}
        return -float(np.mean([fn(est, cycle, **kwargs) for cycle in g.positions]))


def trajectory_scorer(metric: str = "tw_rmse") -> Callable[[Any, Any, Any], float]:
    """A ``scoring=`` callable for scikit-learn's model selection: ``scorer(estimator, X, y=None)``.

    Examples
    --------
    >>> from sklearn.model_selection import GridSearchCV  # doctest: +SKIP
    >>> GridSearchCV(KeypointGeneraliser(), {"max_components": [6, 10]}, scoring=trajectory_scorer("shape_rmse"))
    ... # doctest: +SKIP
    """
    _metric(metric)

    def scorer(estimator: Any, X: Any, y: Any = None) -> float:
        return estimator.score(X, metric=metric)

    return scorer
