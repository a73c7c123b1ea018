"""The tempo path's 3:2 correction (``ictus.music.tempo.hemiola_path``) on hand-made saliences."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.music import tempo
from ictus.music.tempo import TempoSalience, hemiola_path

BPO = 36


def _salience(
    n_w: int = 48,
    *,
    path_bin: int = 40,
    strong_bin: int | None = None,
    frm: int = 24,
    path_value: float = 0.4,
) -> tuple[TempoSalience, np.ndarray]:
    """0.5-s windows on a 36-bins-per-octave grid from 40 BPM; the path sits at ``path_bin`` throughout, and from
    window ``frm`` on the strongest tempo is ``strong_bin`` (1.0) with ``path_value`` left at the path."""
    bpm = 40.0 * 2.0 ** (np.arange(84) / BPO)
    sal = np.full((n_w, bpm.size), 0.01)
    sal[:, path_bin] = 1.0
    if strong_bin is not None:
        sal[frm:, path_bin] = path_value
        sal[frm:, strong_bin] = 1.0
    s = TempoSalience(times=np.arange(n_w) * 0.5, bpm=bpm, salience=sal, acf=sal.copy())
    return s, np.full(n_w, path_bin, dtype=np.int64)


@pytest.mark.parametrize("factor", [1.5, 1 / 1.5])
def test_a_path_stuck_at_two_thirds_of_a_stronger_tempo_is_moved_onto_it(factor):
    step = round(np.log2(factor) * BPO)  # 21 bins = 3:2
    sal, path = _salience(path_bin=40, strong_bin=40 + step)
    new, moves = hemiola_path(sal, path)
    assert np.all(new[:24] == 40) and np.all(new[24:] == 40 + step)
    assert moves == [(12.0, 23.5, pytest.approx(factor))]


def test_no_move_for_a_short_stretch_a_strong_path_or_an_octave():
    short = int(tempo.HEMIOLA_MIN_S / 0.5) - 1  # one window short of HEMIOLA_MIN_S
    sal, path = _salience(path_bin=40, strong_bin=61, frm=48 - short)
    assert hemiola_path(sal, path)[1] == []
    sal, path = _salience(
        path_bin=40, strong_bin=61, path_value=tempo.HEMIOLA_PATH + 0.05
    )  # path still strong
    assert hemiola_path(sal, path)[1] == []
    sal, path = _salience(path_bin=30, strong_bin=66)  # an octave: the octave check's business, not this
    assert hemiola_path(sal, path)[1] == []
    sal, path = _salience(path_bin=40)
    new, moves = hemiola_path(sal, path)
    assert moves == [] and np.array_equal(new, path)


def test_the_target_beyond_the_tempo_grid_is_not_taken():
    sal, path = _salience(path_bin=70, strong_bin=None)
    sal.salience[:, -1] = 1.0  # 3:2 of bin 70 is bin 91, off the grid: nothing to move to
    sal.salience[:, 70] = 0.3
    assert hemiola_path(sal, path)[1] == []
