"""--bpm auto: the period from the motion, on simulated takes of known tempo and on the real dance and walk."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ictus.errors import DataError, QualityWarning
from ictus.preprocess.frame import project_hand
from ictus.preprocess.period import autocorrelation, estimate_period
from ictus.preprocess.take import preprocess_take
from ictus.simulate import simulate


def _signal(model, bpm, n_bars=16, seed=0):
    rec = simulate(model=model, subject=1, n_bars=n_bars, tempo_bpm=bpm, random_state=seed).recording
    sig = project_hand(rec.hand, rec.chest, sample_rate=rec.sample_rate, metadata=rec.metadata, three_d=True)
    return rec, sig.signal


@pytest.mark.parametrize(
    ("model", "bpm"), [(1, 120), (3, 90), (4, 130), (5, 110), (6, 100), (7, 120), (1, 72)]
)
def test_simulated_tempo_and_meter_are_found(model, bpm):
    rec, sig = _signal(model, bpm)
    est = estimate_period(sig, sample_rate=rec.sample_rate, channels=(0, 1, 3, 4))
    assert est.beats_per_bar == rec.meter
    assert est.bpm == pytest.approx(bpm, rel=0.01)
    assert est.confidence > 0.9 and est.consistency > 0.8
    # the downbeat is at the lowest point of the mean cycle: the bars start on the same phase every time
    assert 0 <= est.first_downbeat < est.bar_period


def test_meter_given_fixes_the_octave():
    rec, sig = _signal(2, 100)  # the figure-eight: its speed repeats best every two beats
    free = estimate_period(sig, sample_rate=rec.sample_rate)
    assert free.bar_period == pytest.approx(2.4, rel=0.01)  # the bar is right either way
    given = estimate_period(sig, sample_rate=rec.sample_rate, meter=4)
    assert given.beats_per_bar == 4 and given.bpm == pytest.approx(100, rel=0.01) and given.meter_given
    fixed = estimate_period(sig, sample_rate=rec.sample_rate, meter=4, first_beat=1.0)
    assert fixed.first_downbeat == 1.0 and fixed.downbeat_given


def test_aperiodic_or_short_motion_is_refused():
    rng = np.random.default_rng(0)
    walk = np.cumsum(rng.standard_normal((400, 6)), axis=0) * 1e-3
    with pytest.raises(DataError, match="too short"):
        estimate_period(walk[:60], sample_rate=100.0)
    assert autocorrelation(np.ones(10)).max() == 0.0


@pytest.fixture(scope="module")
def mat(shared_data):
    return shared_data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat"


def _run(mat, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", QualityWarning
        )  # the dance drifts in tempo: low consistency is expected
        return preprocess_take(mat, take="dance2", hand="Finger_R", outliers="skip", **kw)


@pytest.mark.slow
@pytest.mark.parametrize("meter", [None, 4])
def test_dance_estimate_beats_every_fixed_tempo(mat, meter):
    auto = _run(mat, bpm="auto", meter=meter)
    est = auto.period
    score = auto.gestures.metadata["preprocess"]["consistency"]["positions"]
    assert auto.recording.meter == est.beats_per_bar
    assert any(n.startswith("tempo from the motion:") for n in auto.notes)
    assert 40 <= est.bpm <= 200 and 0 < est.confidence <= 1
    sweep = {
        bpm: _run(mat, bpm=bpm, meter=est.beats_per_bar).gestures.metadata["preprocess"]["consistency"][
            "positions"
        ]
        for bpm in range(90, 141, 5)
    }
    assert all(score > s for s in sweep.values()), (score, sweep)


def test_walk_gives_a_step_and_a_stride(mat):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", QualityWarning)
        r = preprocess_take(
            mat, take="walk2", hand="Finger_R", bpm="auto", outliers="skip", drop_first=0, drop_last=0
        )
    est = r.period
    # a step is 0.4-0.8 s for a walk; the arm swings once per stride (two steps)
    assert 0.4 < est.beat_period < 0.8 and est.beats_per_bar == 2
