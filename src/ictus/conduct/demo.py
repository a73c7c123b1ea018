"""The embedded default behind ``make demo``: everything ictus does, on data it generates itself.

Five conducting models are simulated and preprocessed, a gesture is learned from each, ictus's own
synthesised music is beat-tracked and conducted with the model-1 gesture, and the page that plays it is written.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ictus.io.atomic import atomic_folder, atomic_open

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None]

MODELS = (1, 2, 3, 4, 5)
MAX_MUSIC_SECONDS = 600.0  # the demo synthesises its piece in memory
MIN_MUSIC_SECONDS = 5.0  # enough beats to track a tempo and conduct a few bars


@dataclass
class DemoSummary:
    """What the demo produced and measured."""

    out: Path
    models: dict[int, dict[str, Any]] = field(default_factory=dict)
    music: dict[str, Any] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "out": str(self.out),
            "models": {str(k): v for k, v in self.models.items()},
            "music": self.music,
            "seconds": self.seconds,
            "files": sorted(self.files),
        }


def run_demo(
    out: str | os.PathLike,
    *,
    seed: int = 0,
    n_bars: int = 40,
    music_seconds: float = 30.0,
    video: bool = True,
    html: bool = True,
    progress: Progress | None = None,
) -> DemoSummary:
    """Run the whole demonstration and write it under ``out``.

    Parameters
    ----------
    out : path
        Output folder (created).
    seed : int
        Seed of every random step (simulation, learning, music synthesis).
    n_bars : int
        Bars per simulated recording.
    music_seconds : float
        Length of the synthesised piece.
    video, html : bool
        Whether to render the MP4 and the web player.
    progress : callable, optional
        ``progress(description, completed, total)``.

    Returns
    -------
    DemoSummary
    """
    from ictus._validate import positive_float, positive_int
    from ictus.errors import ParameterError
    from ictus.io.csv_export import trajectory_to_csv
    from ictus.io.npz import save_gestures, save_recording
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.render.learn_figures import montage, write_report
    from ictus.render.preprocess_figures import plot_gestures
    from ictus.simulate import simulate

    out = Path(out)
    # validate everything before the output folder is created
    positive_int(n_bars, "n_bars", minimum=3)
    if not MIN_MUSIC_SECONDS <= positive_float(music_seconds, "music_seconds") <= MAX_MUSIC_SECONDS:
        raise ParameterError(
            f"music_seconds must be between {MIN_MUSIC_SECONDS:g} and {MAX_MUSIC_SECONDS:g} s, got {music_seconds:g}"
        )
    max_seed = 2**32 - 1 - max(MODELS)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= max_seed:
        raise ParameterError(f"seed must be an integer in 0..{max_seed}, got {seed!r}")
    if out.exists() and not out.is_dir():
        raise ParameterError(f"output folder {out} exists and is not a folder; choose another path")
    # the folder is written as a whole (a temporary folder, swapped in at the end); a failure leaves it as it was
    with atomic_folder(out, command="ictus demo") as work:
        summary = DemoSummary(out=out)
        report = progress or (lambda *_: None)
        gestures_by_model = {}
        learned = {}

        steps = len(MODELS)
        t0 = time.perf_counter()
        for i, model in enumerate(MODELS):
            report("simulate + preprocess + learn", i, steps)
            mdir = work / f"model{model}"
            mdir.mkdir(exist_ok=True)
            sim = simulate(model=model, subject=1, n_bars=n_bars, random_state=seed + model)
            save_recording(sim.recording, mdir / "recording.npz")
            trajectory_to_csv(
                mdir / "truth.csv", sim.truth.t, sim.truth.template, ("pos_x", "pos_y", "vel_x", "vel_y")
            )
            gestures = preprocess(sim.recording)
            save_gestures(gestures, mdir / "gestures.npz")
            plot_gestures(gestures, mdir / "gestures.png")
            t_fit = time.perf_counter()
            est = KeypointGeneraliser(random_state=seed).fit(gestures)
            fit_s = time.perf_counter() - t_fit
            est.gesture_.save(mdir / "gesture.json")
            write_report(est, gestures, mdir / "report")
            gestures_by_model[model] = gestures
            learned[model] = est
            import numpy as np

            t = sim.truth.t
            est_values = np.concatenate([est.gesture_.position(t), est.gesture_.velocity(t)], axis=1)
            rmse = float(
                np.sqrt(np.mean(np.sum((est_values[:, :2] - sim.truth.template[:, :2]) ** 2, axis=1)))
            )
            summary.models[model] = {
                "cycles": gestures.n_cycles,
                "shape": list(gestures.shape),
                "n_states": int(est.n_states_),
                "fit_seconds": round(fit_s, 4),
                "position_rmse_vs_truth_m": round(rmse, 5),
            }
        report("simulate + preprocess + learn", steps, steps)
        montage({m: learned[m] for m in MODELS}, work / "fig10_montage.png")
        summary.seconds["models"] = round(time.perf_counter() - t0, 2)

        t1 = time.perf_counter()
        summary.music = _conduct_demo_music(
            work, learned, seed=seed, music_seconds=music_seconds, video=video, html=html, progress=progress
        )
        summary.seconds["music"] = round(time.perf_counter() - t1, 2)
        summary.files = [str(p.relative_to(work)) for p in work.rglob("*") if p.is_file()]
        with atomic_open(work / "summary.json", "w") as fh:
            json.dump(summary.to_dict(), fh, indent=1)
    return summary


def _conduct_demo_music(
    out: Path,
    learned: dict[int, Any],
    *,
    seed: int,
    music_seconds: float,
    video: bool,
    html: bool,
    progress: Progress | None,
) -> dict[str, Any]:
    import numpy as np
    import soundfile as sf

    from ictus.conduct.offline import conduct
    from ictus.conduct.outputs import write_outputs
    from ictus.io.atomic import atomic_path
    from ictus.music.beatfile import write_beats
    from ictus.music.evaluate import evaluate_beats
    from ictus.music.synth import synthesise_demo
    from ictus.render.player import write_player

    mdir = out / "music"
    mdir.mkdir(exist_ok=True)
    music = synthesise_demo(duration=music_seconds, random_state=seed)
    wav = mdir / "demo_music.wav"
    with atomic_path(wav) as tmp:
        sf.write(tmp, music.y, music.sr, format="WAV")
    write_beats(mdir / "true_beats.txt", music.beats, header="exact beat times of the synthesised demo music")
    performance = conduct(wav, learned[1].gesture_, progress=progress)
    folder = mdir / "conduct"
    folder.mkdir(exist_ok=True)
    write_outputs(folder, performance, song=wav, video=video, html=False, progress=progress)
    scores = evaluate_beats(music.beats.times, performance.beats.times)
    true_down = music.beats.downbeats
    tracked_down = performance.beats.downbeats
    # a downbeat is right when a tracked downbeat lies within 70 ms of a true one (mir_eval's F window)
    hits = sum(bool(np.any(np.abs(tracked_down - d) <= 0.07)) for d in true_down)
    result: dict[str, Any] = {
        "audio_seconds": round(music_seconds, 2),
        "beats_true": int(music.beats.n_beats),
        "beats_tracked": int(performance.beats.n_beats),
        "downbeat_recall": round(hits / max(1, true_down.size), 4),
        "max_goal_point_error_mm": round(1000 * float(np.nanmax(performance.goal_error)), 4),
    }
    result.update({k: round(float(v), 4) for k, v in scores.items()})
    if html:
        # one performance per learned model, all on the beats tracked once
        performances = [performance] + [
            conduct(wav, est.gesture_, beats=performance.beats)
            for model, est in learned.items()
            if model != 1
        ]
        write_player(mdir / "player", performances, audio_path=wav, title="ictus demo: synthesised music")
    return result
