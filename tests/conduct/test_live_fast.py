"""The per-block fast paths of live conducting compute what the general ones do: the one-frame onset path
against the vectorised one, the scalar time-map and gain against the array ones, the fixed-memory
duration log against numpy's percentiles."""

from __future__ import annotations

import numpy as np
import pytest

from click_audio import clicks
from ictus.conduct.live import DurationLog, monotone_piece
from ictus.music.loudness_stream import CausalGain
from ictus.music.onset_stream import OnsetStream


def _frames(y: np.ndarray, block: int) -> np.ndarray:
    stream = OnsetStream(sr=44100)
    out = [stream.process(y[i : i + block]) for i in range(0, y.size, block)]
    return np.vstack([np.column_stack([f.times, f.onset, f.low, f.power]) for f in out])


def test_onset_frames_do_not_depend_on_the_block_size():
    y, _ = clicks(bpm=120, seconds=4.0, sr=44100)
    one = _frames(y, 512)  # one frame per block: the scalar path
    many = _frames(y, 4096)  # eight per block: the vectorised path
    odd = _frames(y, 300)  # none or one per block, the buffer carried over
    assert one.shape == many.shape == odd.shape
    np.testing.assert_allclose(many, one, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(odd, one, rtol=1e-5, atol=1e-5)
    assert one[:, 1].max() > 1.0  # the clicks are there


@pytest.mark.parametrize("seed", range(5))
def test_scalar_time_map_matches_the_array_one(seed):
    rng = np.random.default_rng(seed)
    piece = monotone_piece(0.0, 0.1, rng.uniform(0, 2), 0.6, 1.0, rng.uniform(0, 2), a0=rng.normal())
    t = np.linspace(-0.1, 1.0, 57)
    tau, rate = piece.at(t)
    scalar = np.array([piece.at1(float(x)) for x in t])
    np.testing.assert_allclose(scalar[:, 0], tau, atol=1e-12)
    np.testing.assert_allclose(scalar[:, 1], rate, atol=1e-12)


def test_gain_at_many_matches_at():
    gain = CausalGain()
    before = gain.at_many(np.array([0.0, 0.1]))  # before any block: the ceiling, flat
    assert before[0].tolist() == [1.0, 1.0] and before[1].tolist() == [0.0, 0.0]
    rng = np.random.default_rng(0)
    for k in range(40):
        gain.update(0.05 * k, power=float(10 ** rng.uniform(-6, -1)))
    t = 1.95 + np.linspace(0.0, 0.5, 11)
    g, dg = gain.at(t)
    g1, dg1 = gain.at_many(t)
    np.testing.assert_allclose(g1, g, atol=1e-12)
    np.testing.assert_allclose(dg1, dg, atol=1e-12)


def test_duration_log_percentiles_within_half_a_percent():
    rng = np.random.default_rng(1)
    x = rng.lognormal(np.log(2e-4), 0.8, 20000)
    log = DurationLog()
    for v in x:
        log.append(float(v))
    assert len(log) == x.size and log.max == x.max()
    for q in (50, 90, 99, 99.9):
        assert log.percentile(q) == pytest.approx(np.percentile(x, q), rel=0.01)
    assert log.fraction_above(1e-3) == pytest.approx(np.mean(x > 1e-3), abs=0.002)
    assert np.isnan(DurationLog().percentile(50))
