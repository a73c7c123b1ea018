"""Goal points at the stroke's extrema instead of after them: an option beyond the paper.

In the paper (and in people) the beat falls about 0.25 s *after* the extremum of each stroke — the hand bounces
at the lowest point and the listener hears the beat as it leaves it. A musician watching a player that honours
this reads the lead as a sync bug. :func:`at_extrema` shifts the learned bar in time so that each stroke's
extremum (the slowest point before the beat) lands on the beat itself. It is a documented departure from the
paper's goal points (``ictus conduct --goal-points extrema``); the default stays the paper's.
"""

from __future__ import annotations

import numpy as np

from ictus.errors import DataError
from ictus.learn.gesture import GeneralisedGesture

#: Where to look for a stroke's extremum: this fraction of a beat before each goal point.
SEARCH_FRACTION = 0.6


def extremum_leads(gesture: GeneralisedGesture, *, n_samples: int = 2000) -> np.ndarray:
    """How long (s) before each goal point the stroke's extremum comes, shape (meter,).

    The extremum of a stroke is its slowest point (minimum of the position-derivative speed) in the
    :data:`SEARCH_FRACTION` of a beat before the goal point.

    Examples
    --------
    >>> from ictus.simulate import simulate
    >>> from ictus.preprocess import preprocess
    >>> from ictus.learn.generaliser import KeypointGeneraliser
    >>> g = KeypointGeneraliser(random_state=0).fit(preprocess(simulate(model=1, n_bars=20).recording)).gesture_
    >>> bool(0.1 < extremum_leads(g).mean() < 0.4)  # the simulator's people lead by 0.25 s
    True
    """
    if not gesture.periodic:
        raise DataError("goal points at the extrema need a periodic gesture (a conducting bar)")
    beat = gesture.period / gesture.meter
    t = np.arange(n_samples) * gesture.period / n_samples
    speed = np.linalg.norm(gesture.derivative_velocity(t), axis=1)
    leads = []
    for goal in gesture.goal_times:
        window = (goal - t) % gesture.period
        inside = np.flatnonzero(window <= SEARCH_FRACTION * beat)
        slowest = inside[np.argmin(speed[inside])]
        leads.append(float(window[slowest]))
    return np.asarray(leads)


def at_extrema(gesture: GeneralisedGesture) -> GeneralisedGesture:
    """The same bar delayed by the mean extremum lead, so the strokes' extrema fall on the goal points.

    The shifted spline is refitted on the original knots moved by the lead (exact up to rounding);
    ``metadata["goal_points"]`` says ``"extrema"`` and ``metadata["extremum_lead_s"]`` by how much.
    """
    from ictus.learn.spline import fit_periodic_spline

    # rounded as stored in the metadata, so that the gesture is exactly the bar delayed by the lead it states
    lead = round(float(np.mean(extremum_leads(gesture))), 4)
    n = 40 * gesture.coefs.shape[0]
    t = np.arange(n) * gesture.period / n
    values = gesture.evaluate(
        t - lead
    )  # g'(t) = g(t - lead): what happened at the extremum now happens at the beat
    k = gesture.degree
    # the old bar line is a knot too: moved by the lead it joins the interior knots (the new bar line at 0 is one
    # anyway), so the shifted spline lies in the new spline space and the refit is exact
    interior = np.unique(np.r_[gesture.knots[k : -k - 1] + lead] % gesture.period)
    interior = interior[(interior > 1e-9) & (interior < gesture.period - 1e-9)]
    # every moved knot is kept (the default gesture has knots two samples apart, so one may land near the bar line)
    knots, coefs = fit_periodic_spline(t, values, interior, gesture.period, min_gap=1e-9 * gesture.period)
    fields = {name: getattr(gesture, name) for name in ("period", "channels", "meter", "degree", "periodic",
                                                         "velocity_source", "method")}  # fmt: skip
    return GeneralisedGesture(
        knots=knots, coefs=coefs, keypoint_times=np.sort((gesture.keypoint_times + lead) % gesture.period),
        metadata={**gesture.metadata, "goal_points": "extrema", "extremum_lead_s": lead}, **fields,
    )  # fmt: skip
