"""Tuning-only study of the open-shape cut-off and the refinement's round cap (issue 14, eighth session).

Leave-one-out on the tuning material of ``benchmarks.lasa_tune_refine_start`` only: the LASA shapes
``lasa_names()[0::2]`` and the 8 synthetic multi-start sets pooled from that half; the held-out half
``lasa_names()[1::2]`` is never read here. For every variant prints the mean over shapes of the per-shape mean
time-warped RMSE, shape RMSE (mm) and mean squared jerk (m²/s⁶), and how many folds stopped at the round cap with
the reference still changing (docs/method.md, "The open-shape cut-off, again").

``.venv/bin/python -m benchmarks.lasa_tune_open_smoothing``
"""

from __future__ import annotations

import numpy as np

#: (label, cut-off in harmonics per movement, refinement round cap)
VARIANTS = (
    ("cut-off 6, cap 20", 6.0, 20),
    ("cut-off 6, cap 40", 6.0, 40),
    ("cut-off 6, cap 80", 6.0, 80),
    ("cut-off 7, cap 20", 7.0, 20),
    ("cut-off 8, cap 20", 8.0, 20),
)


def leave_one_out(shapes: list, cutoff: float, rounds: int) -> tuple[np.ndarray, int]:
    """Per shape the mean over folds of (time-warped RMSE, shape RMSE, mean squared jerk); folds at the cap."""
    from ictus.compare.lasa import lasa_gestures, resample_demo
    from ictus.compare.run import score_trajectory
    from ictus.learn import generaliser
    from ictus.learn.generaliser import KeypointGeneraliser

    saved = generaliser.REFINE_ROUNDS
    generaliser.REFINE_ROUNDS = rounds  # the cap is a module constant, not a parameter
    try:
        per_shape, capped = [], 0
        for shape in shapes:
            folds = []
            for k in range(shape.n_demos):
                train = lasa_gestures(shape, demos=[i for i in range(shape.n_demos) if i != k])
                held = resample_demo(shape.t[k], shape.pos[k], train.n_samples)
                span = float(train.t[-1] - train.t[0])
                grid = train.t[0] + np.linspace(0.0, span, train.n_samples)
                est = KeypointGeneraliser(periodic=False, random_state=0, smoothing=cutoff).fit(train)
                changes = est.refine_changes_
                capped += int(changes.size == rounds and changes[-1] >= generaliser.REFINE_TOL)
                s = score_trajectory(
                    est.gesture_.position(grid),
                    held,
                    period=span,
                    goal_times=None,
                    periodic=False,
                    smooth_truth=False,
                )
                folds.append((s["tw_rmse"], s["shape_rmse"], s["jerk_ms"]))
            per_shape.append(np.mean(folds, axis=0))
    finally:
        generaliser.REFINE_ROUNDS = saved
    return np.array(per_shape), capped


def main() -> None:
    from benchmarks.lasa_tune_refine_start import synthetic_shapes, tuning_shapes

    shapes = tuning_shapes()
    for label, material in (("tuning half", shapes), ("synthetic multi-start", synthetic_shapes(shapes))):
        print(f"{label} ({len(material)} shapes), mean over shapes: time-warped / shape RMSE mm, jerk m²/s⁶")
        for name, cutoff, rounds in VARIANTS:
            per, capped = leave_one_out(material, cutoff, rounds)
            tw, shape, jerk = per.mean(axis=0)
            print(f"  {name:18s} {tw * 1e3:.3f} / {shape * 1e3:.3f}, {jerk:.3f}; {capped} folds at the cap")


if __name__ == "__main__":
    main()
