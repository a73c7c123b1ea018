"""The kinds of batch job: which ictus command each one runs, what it writes, and the metrics read back from it.

Metrics are read from the job's own output files after the command ran, so they never depend on what the
command prints; a metric the output does not carry is left empty (``None``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: the metric columns every summary row has (a kind fills those it knows)
METRICS = (
    "fit_seconds",
    "n_cycles",
    "n_states",
    "consistency",
    "meter",
    "n_beats",
    "tempo_bpm",
    "f_measure",
    "shape_rmse",
    "goal_point_error",
)

#: ``ictus benchmark`` options a benchmark row may set; the others (outputs, --real …) make no sense per cell
BENCHMARK_OPTIONS = ("models", "subjects", "seeds", "bars", "warp", "methods", "threads")


@dataclass(frozen=True)
class Kind:
    """One kind of job.

    Attributes
    ----------
    name : str
        The ``kind`` column's value.
    command : str
        The ictus command whose parser reads the row's options (and, except for benchmark cells, runs the job).
    output : str or None
        What ``--out`` is inside the job folder (a file or folder name); ``None``: the kind has no ``--out``.
    outputs : tuple of str
        Other output options (parameter names) whose value must be a bare name, written inside the job folder.
    takes_gesture : bool
        Whether the ``gesture`` column means ``--gesture``.
    takes_reference : bool
        Whether the ``reference`` column (a beat file) is used to score the job's beats (F-measure).
    """

    name: str
    command: str
    output: str | None
    outputs: tuple[str, ...] = ()
    takes_gesture: bool = False
    takes_reference: bool = False

    @property
    def needs_input(self) -> bool:
        return self.output is not None


KINDS = {
    "learn": Kind("learn", "learn", "gesture.json", outputs=("csv", "report")),
    "preprocess": Kind("preprocess", "preprocess", "gestures.npz", outputs=("csv",)),
    "conduct": Kind("conduct", "conduct", "conduct", takes_gesture=True, takes_reference=True),
    "benchmark": Kind("benchmark", "benchmark", None),
}


def _number(value: Any) -> float | None:
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None


def find_consistency(metadata: Any) -> float | None:
    """The consistency score a gesture or gestures file carries in its metadata, wherever it is kept.

    Looks for a key containing ``consistency`` at any depth; a per-channel dict or list is averaged, and a
    dict with an ``overall``/``mean``/``score`` entry gives that entry.
    """
    if isinstance(metadata, dict):
        for key, value in metadata.items():
            if "consistency" in str(key).lower():
                score = _score(value)
                if score is not None:
                    return score
        for value in metadata.values():
            found = find_consistency(value)
            if found is not None:
                return found
    return None


def _score(value: Any) -> float | None:
    if isinstance(value, dict):
        for key in ("overall", "mean", "score", "explained"):
            if key in value and _number(value[key]) is not None:
                return _number(value[key])
        value = list(value.values())
    if isinstance(value, list | tuple):
        numbers = [_number(v) for v in value]
        numbers = [v for v in numbers if v is not None]
        return sum(numbers) / len(numbers) if numbers else None
    return _number(value)


def learn_metrics(folder: Path) -> dict[str, Any]:
    """``n_states``, ``n_cycles``, ``meter`` and ``consistency`` from the learned gesture.json."""
    from ictus.io.jsonfile import read_json

    gesture = read_json(folder / KINDS["learn"].output)["gesture"]
    meta = gesture.get("metadata", {})
    return {
        "n_states": meta.get("n_states"),
        "n_cycles": meta.get("n_cycles"),
        "meter": gesture.get("meter"),
        "consistency": find_consistency(meta),
    }


def preprocess_metrics(folder: Path) -> dict[str, Any]:
    """``n_cycles``, ``meter`` and ``consistency`` from the written gestures.npz."""
    from ictus.io.npz import load_gestures

    gestures = load_gestures(folder / KINDS["preprocess"].output)
    return {
        "n_cycles": gestures.n_cycles,
        "meter": gestures.meter,
        "consistency": find_consistency(gestures.metadata),
    }


def conduct_metrics(folder: Path, reference: Path | None = None) -> dict[str, Any]:
    """``n_beats``, ``meter`` and the median ``tempo_bpm`` from beats.txt; ``f_measure`` against ``reference``."""
    import numpy as np

    from ictus.conduct.outputs import BEATS_TXT
    from ictus.music.beatfile import read_beats

    beats = read_beats(folder / KINDS["conduct"].output / BEATS_TXT, meter=1)  # the file's own numbering
    times = np.asarray(beats.times, dtype=float)
    gaps = np.diff(times)
    out: dict[str, Any] = {
        "n_beats": int(times.size),
        "meter": int(np.max(beats.beat_in_bar)) if times.size else None,  # the largest meter of the piece
        "tempo_bpm": float(60.0 / np.median(gaps)) if gaps.size else None,  # [s/min] / [s/beat]
    }
    if reference is not None:
        from ictus.music.evaluate import evaluate_beats

        out["f_measure"] = float(evaluate_beats(read_beats(reference).times, times)["f_measure"])
    return out


def cell_metrics(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The key-point method's shape RMSE, goal-point error and fit time in one benchmark cell."""
    wanted = {"shape_rmse", "goal_point_error", "fit_seconds"}
    return {
        r["metric"]: _number(r["value"])
        for r in records
        if r["method"] == "keypoint" and r["metric"] in wanted
    }
