"""Bar phase: assignment, estimation on synthesised music (every phase) and on GTZAN country."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, ParameterError
from ictus.music.downbeat import assign_bars, downbeat_accuracy, estimate_downbeat_phase
from ictus.music.features import spectral_features
from ictus.music.synth import synthesise_demo
from ictus.music.types import Beats


@pytest.mark.parametrize(
    ("n", "meter", "phase", "expected"),
    [(5, 4, 0, [1, 2, 3, 4, 1]), (5, 3, 2, [2, 3, 1, 2, 3]), (4, 2, 1, [2, 1, 2, 1]), (3, 1, 0, [1, 1, 1])],
)
def test_assign_bars(n, meter, phase, expected):
    assert assign_bars(n, meter=meter, phase=phase).tolist() == expected


@pytest.mark.parametrize("meter", [3, 4])
def test_every_phase_of_demo_music(meter):
    music = synthesise_demo(duration=20.0, meter=meter, random_state=5)
    features = spectral_features(music.y, music.sr)
    times = music.beats.times
    for skip in range(
        meter
    ):  # drop the first beats so that the downbeat moves to phase (meter - skip) % meter
        phase = estimate_downbeat_phase(times[skip:], features=features, meter=meter)
        assert phase == (meter - skip) % meter


def test_gtzan_downbeats_with_true_beats(shared_data):
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats

    folder = shared_data / "beats_gtzan_country"
    audio = load_audio(folder / "country.00000.wav")
    ref = read_beats(folder / "gtzan_country_00000.beats")
    phase = estimate_downbeat_phase(ref.times, y=audio.y, sr=audio.sr, meter=4)
    est = Beats(times=ref.times, beat_in_bar=assign_bars(ref.n_beats, meter=4, phase=phase), meter=4)
    assert downbeat_accuracy(est, ref) == 1.0


def test_accuracy_and_errors():
    ref = Beats(times=np.arange(8.0), beat_in_bar=assign_bars(8, meter=4, phase=0))
    wrong = Beats(times=np.arange(8.0), beat_in_bar=assign_bars(8, meter=4, phase=1))
    assert downbeat_accuracy(ref, ref) == 1.0 and downbeat_accuracy(wrong, ref) == 0.0
    with pytest.raises(DataError, match="too few"):
        estimate_downbeat_phase(np.array([1.0, 2.0]), y=np.zeros(10), sr=10, meter=4)
    with pytest.raises(ParameterError, match="needs features or audio"):
        estimate_downbeat_phase(np.arange(8.0), meter=4)
