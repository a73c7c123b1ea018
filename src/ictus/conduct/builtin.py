"""Built-in gestures, one per meter (2/4, 3/4, 4/4, 6/8), so that ``ictus conduct SONG`` works with no gesture
of one's own: learned by ictus from its own simulator and shipped as versioned JSON package data.

How they are made (:func:`make_builtin`, and ``python -m ictus.conduct.builtin`` rewrites the files):
simulate 24 bars of the classical pattern of the meter (simulator model 1 for 4/4, 6 for 3/4, 7 for 2/4,
8 for 6/8 in two), subject 1, 120 BPM, seed 0 → preprocess with the defaults (drop first and last bar,
200 samples per bar, method-2 normalisation) → ``KeypointGeneraliser(random_state=0)``. A test regenerates
them and compares with the shipped files.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from ictus.errors import ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.meter import KNOWN_METERS, TimeSignature, parse_meter

#: Simulator model learned for each built-in meter.
BUILTIN_MODELS = {"2/4": 7, "3/4": 6, "4/4": 1, "6/8": 8}
#: Recipe, recorded in every built-in gesture's metadata.
RECIPE = {"subject": 1, "n_bars": 24, "bpm": 120.0, "random_state": 0}


def _file_name(label: str) -> str:
    return f"builtin-{label.replace('/', '-')}.json"


def make_builtin(meter: str | TimeSignature) -> GeneralisedGesture:
    """Learn the built-in gesture of ``meter`` from the simulator (the recipe in the module docstring)."""
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    label = parse_meter(meter).label
    if label not in BUILTIN_MODELS:
        raise ParameterError(f"no built-in gesture for {label}; built-in meters: {', '.join(KNOWN_METERS)}")
    model = BUILTIN_MODELS[label]
    sim = simulate(
        model=model, subject=RECIPE["subject"], n_bars=RECIPE["n_bars"], tempo_bpm=RECIPE["bpm"],
        random_state=RECIPE["random_state"],
    )  # fmt: skip
    gesture = KeypointGeneraliser(random_state=RECIPE["random_state"]).fit(preprocess(sim.recording)).gesture_
    meta = {
        **gesture.metadata,
        "builtin": label,
        "time_signature": label,
        "simulator_model": model,
        "recipe": dict(RECIPE),
    }
    return GeneralisedGesture(**{**_fields(gesture), "metadata": meta})


def _fields(gesture: GeneralisedGesture) -> dict:
    from dataclasses import fields

    return {f.name: getattr(gesture, f.name) for f in fields(gesture)}


def builtin_gesture(meter: str | int | TimeSignature) -> GeneralisedGesture:
    """The shipped built-in gesture of ``meter`` (``"2/4"``, ``"3/4"``, ``"4/4"``, ``"6/8"``; an int N = N/4).

    Raises
    ------
    ParameterError
        For a meter without a built-in gesture.

    Examples
    --------
    >>> g = builtin_gesture("6/8")
    >>> g.meter, g.metadata["time_signature"]
    (2, '6/8')
    """
    label = parse_meter(meter).label
    if label not in BUILTIN_MODELS:
        raise ParameterError(
            f"no built-in gesture for {label}; built-in meters: {', '.join(KNOWN_METERS)}; "
            "learn one with `ictus learn` and pass it with --gesture"
        )
    ref = resources.files("ictus.conduct") / "gestures" / _file_name(label)
    with resources.as_file(ref) as path:
        return GeneralisedGesture.load(path)


def gesture_time_signature(gesture: GeneralisedGesture) -> str:
    """The time signature a gesture beats: its metadata's ``time_signature``, else ``"<meter>/4"``."""
    label = gesture.metadata.get("time_signature")
    return parse_meter(label).label if label else f"{gesture.meter}/4"


def write_builtins(folder: str | os.PathLike | None = None) -> list[Path]:
    """(Re)make every built-in gesture and write it to ``folder`` (default: the package's ``gestures/``)."""
    out = Path(folder) if folder is not None else Path(__file__).resolve().parent / "gestures"
    return [make_builtin(label).save(out / _file_name(label)) for label in BUILTIN_MODELS]


if __name__ == "__main__":  # pragma: no cover - maintenance entry point
    for written in write_builtins():
        print(written)
