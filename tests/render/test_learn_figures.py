"""Figs. 5–9 of a fitted model and the Fig. 10 montage are written as PNGs."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import NotFittedError, ParameterError
from ictus.learn.generaliser import KeypointGeneraliser
from ictus.render.learn_figures import REPORT_FILES, montage, write_report


@pytest.fixture(scope="module")
def fitted():
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model=3, subject=3, n_bars=10, random_state=1).recording)
    return KeypointGeneraliser(random_state=0).fit(g), g


def _is_png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


def test_write_report(fitted, tmp_path):
    est, g = fitted
    paths = write_report(est, g, tmp_path / "report")
    assert set(paths) == set(REPORT_FILES)
    for key, path in paths.items():
        assert path.name == REPORT_FILES[key] and _is_png(path)
    assert not list((tmp_path / "report").glob(".*"))  # no temporary files left


def test_montage(fitted, tmp_path):
    est, _ = fitted
    path = montage({1: est, 2: est.gesture_}, tmp_path / "fig10.png")
    assert _is_png(path)


def test_errors(tmp_path):
    with pytest.raises(NotFittedError, match="fit"):
        write_report(KeypointGeneraliser(), None, tmp_path)
    with pytest.raises(ParameterError, match="at least one"):
        montage({}, tmp_path / "x.png")
    with pytest.raises(NotFittedError, match="model 'a'"):
        montage({"a": KeypointGeneraliser()}, tmp_path / "x.png")
    assert not np.any([p.exists() for p in tmp_path.glob("*.png")])
