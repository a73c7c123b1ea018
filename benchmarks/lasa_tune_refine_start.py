"""Tuning-only study of where the open-shape refinement starts (``KeypointGeneraliser(refine_start=...)``).

Leave-one-out, as ``ictus benchmark --real`` does, but only on the tuning material: the LASA shapes
``lasa_names()[0::2]`` and synthetic multi-start sets that pool demonstrations of two or three single-start shapes
of that half (every LASA demonstration ends at the origin, so a pooled set converges like ``Multi_Models_*``). The
held-out half ``lasa_names()[1::2]`` is never read here. Prints the mean over shapes of the per-shape mean
time-warped and shape RMSE (mm) per start, DBA beside them (docs/method.md, "Where the refinement starts").

``.venv/bin/python -m benchmarks.lasa_tune_refine_start``
"""

from __future__ import annotations

import numpy as np

STARTS = ("keypoint", "mean", "best")
SYNTHETIC_SEED = 1234
N_SYNTHETIC = 8


def tuning_shapes() -> list:
    """The LASA shapes of the tuning half, ``lasa_names()[0::2]``."""
    from ictus.compare.lasa import lasa_names, load_lasa

    return [load_lasa(name) for name in lasa_names()[0::2]]


def synthetic_shapes(shapes: list) -> list:
    """Multi-start sets of 7 demonstrations: 4 + 3 from two single-start shapes or 3 + 2 + 2 from three (seeded)."""
    from ictus.compare.lasa import LasaShape

    single = [s for s in shapes if not s.name.startswith("Multi")]
    rng = np.random.default_rng(SYNTHETIC_SEED)
    out = []
    for k in range(N_SYNTHETIC):
        picks = rng.choice(len(single), size=3 if k % 2 else 2, replace=False)
        counts = (3, 2, 2) if len(picks) == 3 else (4, 3)
        demos = []
        for p, count in zip(picks, counts, strict=True):
            shape = single[p]
            for i in rng.choice(shape.n_demos, size=count, replace=False):
                demos.append((shape.pos[i], shape.vel[i], shape.t[i]))
        demos = [demos[i] for i in rng.permutation(len(demos))]
        name = "syn_" + "+".join(single[p].name for p in picks)
        out.append(
            LasaShape(
                name=name, pos=[d[0] for d in demos], vel=[d[1] for d in demos], t=[d[2] for d in demos]
            )
        )
    return out


def leave_one_out(shapes: list) -> dict[str, dict[str, np.ndarray]]:
    """Per method (each refinement start, and DBA), per shape: (time-warped, shape) RMSE of every fold, metres."""
    from ictus.baselines import interior_knot_count
    from ictus.baselines.dba import DBAGeneraliser
    from ictus.compare.lasa import lasa_gestures, resample_demo
    from ictus.compare.run import score_trajectory
    from ictus.learn.generaliser import KeypointGeneraliser

    scores: dict[str, dict[str, list]] = {}
    for shape in shapes:
        for k in range(shape.n_demos):
            train = lasa_gestures(shape, demos=[i for i in range(shape.n_demos) if i != k])
            held = resample_demo(shape.t[k], shape.pos[k], train.n_samples)
            span = float(train.t[-1] - train.t[0])
            grid = train.t[0] + np.linspace(0.0, span, train.n_samples)
            fitted = {
                start: KeypointGeneraliser(periodic=False, random_state=0, refine_start=start).fit(train)
                for start in STARTS
            }
            paper = KeypointGeneraliser(periodic=False, random_state=0, method="paper").fit(train)
            knots = max(1, interior_knot_count(paper.gesture_))
            gestures = {name: est.gesture_ for name, est in fitted.items()}
            gestures["dba"] = DBAGeneraliser(n_knots=knots, periodic=False).fit(train).gesture_
            for name, gesture in gestures.items():
                s = score_trajectory(
                    gesture.position(grid),
                    held,
                    period=span,
                    goal_times=None,
                    periodic=False,
                    smooth_truth=False,
                )
                scores.setdefault(name, {}).setdefault(shape.name, []).append((s["tw_rmse"], s["shape_rmse"]))
    return {m: {n: np.array(v) for n, v in per.items()} for m, per in scores.items()}


def main() -> None:
    shapes = tuning_shapes()
    for label, material in (("tuning half", shapes), ("synthetic multi-start", synthetic_shapes(shapes))):
        scores = leave_one_out(material)
        print(f"{label} ({len(material)} shapes), mean over shapes: time-warped / shape RMSE mm")
        for method, per in scores.items():
            means = np.array([v.mean(axis=0) for v in per.values()]) * 1e3
            print(f"  {method:9s} {means[:, 0].mean():.3f} / {means[:, 1].mean():.3f}")


if __name__ == "__main__":
    main()
