"""The first hour in Python: help(ictus) says where to start, the public API is listed, reprs are short."""

import subprocess
import sys
from pathlib import Path

import numpy as np

import ictus

PUBLIC = {"simulate", "read_recording", "preprocess", "KeypointGeneraliser", "conduct", "Recording", "Gestures",
          "GeneralisedGesture", "Beats", "Trajectory", "Performance", "IctusError"}  # fmt: skip


def test_all_and_dir_list_the_public_api():
    assert PUBLIC <= set(ictus.__all__) and PUBLIC <= set(dir(ictus))
    assert "importlib" not in dir(ictus) and "Any" not in dir(ictus)
    for name in ictus.__all__:
        assert getattr(ictus, name) is not None
    assert "Where to start" in ictus.__doc__ and "ictus.conduct(" in ictus.__doc__


def test_the_pipeline_packages_are_callable_even_after_their_submodules_are_imported():
    import ictus.preprocess.pipeline
    import ictus.simulate.simulator  # binds the package to ictus.simulate

    sim = ictus.simulate(model=1, n_bars=6, random_state=0)
    assert isinstance(sim.recording, ictus.Recording)
    assert isinstance(ictus.preprocess(sim.recording), ictus.Gestures)
    assert callable(ictus.conduct)


def test_ships_py_typed():
    assert (Path(ictus.__file__).parent / "py.typed").is_file()


def test_reprs_are_short():
    sim = ictus.simulate(model=1, n_bars=6, random_state=0)
    gestures = ictus.preprocess(sim.recording)
    beats = ictus.Beats(times=np.arange(8) * 0.5, beat_in_bar=np.arange(8) % 4 + 1)
    for obj in (sim, sim.recording, gestures, beats):
        text = repr(obj)
        assert len(text) < 200 and "array(" not in text, text


def test_import_ictus_is_light():
    code = "import sys, ictus; print(sorted(m for m in ('numpy', 'scipy', 'sklearn') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
