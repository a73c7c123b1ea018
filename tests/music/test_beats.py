"""Beat tracking: exact on clicks, follows tempo changes, no octave error on real music; `ictus beats`."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from ictus.errors import DataError, ParameterError, QualityWarning
from ictus.music.beats import track_beats
from ictus.music.evaluate import evaluate_beats, octave_ratio
from ictus.music.features import onset_envelope
from ictus.music.synth import synthesise_demo, synthesise_glide


@pytest.fixture(scope="module")
def glide():
    music = synthesise_glide(duration=40.0)
    return music, track_beats(y=music.y, sr=music.sr)


@pytest.fixture(scope="module")
def gtzan(shared_data):
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats

    folder = shared_data / "beats_gtzan_country"
    audio = load_audio(folder / "country.00000.wav")
    return audio, read_beats(folder / "gtzan_country_00000.beats"), track_beats(y=audio.y, sr=audio.sr)


def test_clicks_are_exact_and_tempo_is_followed(glide):
    music, beats = glide
    truth = music.beats.times
    assert beats.n_beats == truth.size
    assert np.max(np.abs(beats.times - truth)) < 0.002  # within 2 ms of every click
    assert beats.source == "tracked" and 0.0 <= beats.confidence <= 1.0
    assert beats.metadata["snapped_fraction"] == 1.0
    # the tempo curve follows the 90 → 140 → 90 BPM glide instead of one fixed tempo
    true_bpm = np.interp(beats.tempo_times, music.beats.tempo_times, music.beats.tempo_bpm)
    inside = (beats.tempo_times > 4) & (beats.tempo_times < 36)
    np.testing.assert_allclose(beats.tempo_bpm[inside], true_bpm[inside], rtol=0.05)
    scores = evaluate_beats(truth, beats)
    assert scores["f_measure"] == 1.0 and scores["cmlt"] == 1.0


def _metronome(bpm: float, *, accent_every: int, accent_gain: float, seconds: float = 20.0, sr: int = 22050):
    rng = np.random.default_rng(int(bpm))
    y = rng.standard_normal(int(seconds * sr)) * 0.003  # a little room noise
    times = np.arange(0.3, seconds - 0.1, 60.0 / bpm)
    k = np.arange(int(0.03 * sr)) / sr
    for i, t in enumerate(times):
        gain = accent_gain if i % accent_every == 0 else 1.0
        start = round(t * sr)
        y[start : start + k.size] += 0.3 * gain * np.sin(2 * np.pi * 1000 * k) * np.exp(-k / 0.005)
    return y.astype(np.float32), sr, times


@pytest.mark.parametrize(
    ("bpm", "accent_every", "accent_gain"),
    [(40, 4, 2.0), (90, 2, 4.0), (150, 4, 2.0), (200, 4, 2.0)],  # 4.0 = a 12 dB accent every other click
)
def test_metronome_is_exact_at_its_own_level(bpm, accent_every, accent_gain):
    y, sr, truth = _metronome(bpm, accent_every=accent_every, accent_gain=accent_gain)
    beats = track_beats(y=y, sr=sr)
    assert beats.n_beats == truth.size  # no octave error, no extra beat after the last click
    assert np.max(np.abs(beats.times - truth)) < 0.002


def test_fast_strongly_accented_metronome_is_beaten_in_two():
    y, sr, truth = _metronome(200, accent_every=2, accent_gain=4.0)
    beats = track_beats(y=y, sr=sr)  # 200 BPM with a 12 dB accent every other click: the half level
    np.testing.assert_allclose(beats.times, truth[0::2], atol=0.002)


# 120→75 and 75→120: the path takes the nearer octave of one side; fixed by the section-wise octave check
@pytest.mark.parametrize(("before", "after"), [(80, 120), (130, 90), (120, 75), (75, 120)])
def test_sudden_tempo_change_is_followed(before, after):
    tempo = [(0.0, before), (0.5, before), (0.5005, after), (1.0, after)]  # subito at 20 s
    music = synthesise_demo(duration=40.0, tempo=tempo, random_state=2)
    beats = track_beats(y=music.y, sr=music.sr)
    assert evaluate_beats(music.beats.times, beats.times)["cmlt"] >= 0.95
    late = beats.tempo_times > 25
    np.testing.assert_allclose(beats.tempo_bpm[late], after, rtol=0.03)


@pytest.mark.parametrize("bpm", [55, 85, 150])
def test_steady_demo_music_at_its_own_level(bpm):
    music = synthesise_demo(duration=20.0, tempo=[(0.0, bpm)], random_state=1)
    beats = track_beats(y=music.y, sr=music.sr)
    assert evaluate_beats(music.beats.times, beats.times)["cmlt"] == 1.0


def test_glide_downbeats_found(glide):
    music, beats = glide
    np.testing.assert_array_equal(beats.beat_in_bar, music.beats.beat_in_bar)


def test_demo_music_in_three(shared_data):
    music = synthesise_demo(duration=20.0, meter=3, random_state=2)
    beats = track_beats(y=music.y, sr=music.sr, meter=3)
    assert beats.meter == 3
    assert evaluate_beats(music.beats.times, beats.times)["f_measure"] == 1.0
    np.testing.assert_array_equal(beats.beat_in_bar, music.beats.beat_in_bar)
    assert np.median(np.abs(beats.times - music.beats.times)) < 0.002


def test_gtzan_country_no_octave_error(gtzan):
    _, ref, beats = gtzan
    scores = evaluate_beats(ref.times, beats.times)
    assert octave_ratio(ref.times, beats.times) == pytest.approx(1.0, abs=0.05)
    assert scores["f_measure"] >= 0.95 and scores["cmlt"] >= 0.94
    assert 80 <= beats.metadata["median_bpm"] <= 90


def test_first_downbeat_overrides_the_phase(gtzan):
    audio, _, beats = gtzan
    moved = track_beats(y=audio.y, sr=audio.sr, meter="4/4", first_downbeat=float(beats.times[5]))
    np.testing.assert_array_equal(moved.times, beats.times)
    assert moved.beat_in_bar[5] == 1 and moved.metadata["bar_phase_source"] == "given"
    assert moved.beat_in_bar[:4].tolist() == [4, 1, 2, 3]


def test_onset_envelope_input_and_tempo_range():
    music = synthesise_demo(duration=12.0, tempo=[(0.0, 110.0)], random_state=0)
    env = onset_envelope(music.y, music.sr)
    beats = track_beats(onset_envelope=env)
    assert evaluate_beats(music.beats.times, beats.times, min_beat_time=2.0)["f_measure"] == 1.0
    assert beats.metadata["bar_phase_source"] == "default"
    fast = track_beats(y=music.y, sr=music.sr, min_bpm=150, max_bpm=260)  # forced to the double level
    assert np.median(fast.tempo_bpm) == pytest.approx(2 * np.median(beats.tempo_bpm), rel=0.1)


def test_noise_has_low_confidence():
    rng = np.random.default_rng(0)
    noise = rng.standard_normal(22050 * 10).astype(np.float32) * 0.1
    y, sr, _ = _metronome(100, accent_every=4, accent_gain=2.0, seconds=10.0)
    with pytest.warns(QualityWarning, match=r"confidence is 0\.[0-2]"):
        beats = track_beats(y=noise, sr=22050)
    assert beats.confidence < 0.3 < 0.9 < track_beats(y=y, sr=sr).confidence


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({}, ParameterError, "needs audio"),
        ({"y": np.zeros(22050 * 3), "sr": 22050}, DataError, "silent"),
        ({"y": np.ones(11025), "sr": 22050}, DataError, "shorter"),
        ({"y": np.ones(22050 * 3)}, ParameterError, "sr"),
        *[
            ({"y": np.ones(22050 * 3), "sr": sr}, ParameterError, "sr must be")
            for sr in (1e-6, np.inf, np.nan)
        ],
        ({"onset_envelope": np.ones(500), "min_bpm": 100, "max_bpm": 120}, ParameterError, "at least 1.5"),
        ({"onset_envelope": np.ones(500)}, DataError, "flat"),
        ({"onset_envelope": np.ones(500), "meter": 0}, ParameterError, "meter must be 2/4, 3/4, 4/4 or 6/8"),
        ({"onset_envelope": np.ones(500), "first_downbeat": -1.0}, ParameterError, "first_downbeat must be"),
    ],
)
def test_bad_input(kwargs, error, match):
    with pytest.raises(error, match=match):
        track_beats(**kwargs)


# ---- `ictus beats` -------------------------------------------------------------------------------


def test_cli_prints_beats_tempo_and_scores(shared_data, tmp_path, capsys):
    from ictus.cli.main import main
    from ictus.music.beatfile import read_beats

    folder = shared_data / "beats_gtzan_country"
    out = tmp_path / "beats.txt"
    code = main(
        [
            "beats",
            str(folder / "country.00000.wav"),
            "--reference",
            str(folder / "gtzan_country_00000.beats"),
            "--out",
            str(out),
            "--meter",
            "4/4",
        ]
    )
    text = capsys.readouterr().out
    assert code == 0
    assert "BPM" in text and "F-measure" in text and "CMLt" in text and "AMLt" in text and "Cemgil" in text
    written = read_beats(out)
    assert written.n_beats > 30 and written.metadata["has_beat_in_bar"]


def _bad_file(tmp_path, kind):
    if kind == "silence":
        path = tmp_path / "silence.wav"
        sf.write(path, np.zeros(44100, dtype=np.float32), 22050)
    elif kind == "short":
        path = tmp_path / "short.wav"
        sf.write(path, 0.5 * np.sin(np.arange(11025, dtype=np.float32)), 22050)
    elif kind == "corrupt":
        path = tmp_path / "corrupt.flac"
        sf.write(path, 0.5 * np.sin(np.arange(44100, dtype=np.float32)), 22050)
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 3])
    elif kind == "unsupported":
        path = tmp_path / "song.m4a"
        path.write_bytes(b"\x00\x00\x00\x20ftypM4A \x00\x00\x00\x00M4A mp42isom" + bytes(4000))
    else:
        path = tmp_path / "letter.mp3"
        path.write_text("Dear conductor,\n" * 100)
    return path


@pytest.mark.parametrize("kind", ["silence", "short", "corrupt", "unsupported", "not_audio"])
def test_cli_bad_audio_one_line_exit_2_nothing_written(tmp_path, capsys, kind):
    from ictus.cli.main import main

    song = _bad_file(tmp_path, kind)
    out = tmp_path / "beats.txt"
    assert main(["beats", str(song), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and str(song.name) in err and len(err.splitlines()) == 1
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [song.name]


def test_cli_refuses_to_overwrite_input_and_bad_meter(tmp_path, capsys):
    from ictus.cli.main import main

    song = tmp_path / "clicks.wav"
    glide = synthesise_glide(duration=6.0)
    sf.write(song, glide.y, glide.sr)
    before = song.read_bytes()
    assert main(["beats", str(song), "--out", str(song)]) == 2
    assert "also an input" in capsys.readouterr().err
    assert song.read_bytes() == before
    assert main(["beats", str(song), "--meter", "four"]) == 2
    assert "--meter must be 2/4, 3/4, 4/4 or 6/8" in capsys.readouterr().err


# ---- tempo salience, prior and path (ictus.music.tempo) ----------------------------------------------


def test_tempo_salience_peaks_at_the_click_rate_not_its_half():
    from ictus.music.tempo import TempoPrior, refine_path, tempo_salience, viterbi_tempo

    fps = 43.0
    onset = np.zeros(int(30 * fps))
    onset[np.round(np.arange(0.5, 29.5, 60 / 140) * fps).astype(int)] = 1.0  # a 140 BPM click train
    sal = tempo_salience(onset, fps=fps)
    assert sal.salience.shape == (sal.times.size, sal.bpm.size) and sal.salience.max() <= 1.0
    best = sal.bpm[np.argmax(sal.salience.mean(axis=0))]
    assert best == pytest.approx(140, rel=0.03)
    # even a prior centred at 70 BPM does not halve it: the Fourier term has no 70 BPM component
    path = viterbi_tempo(sal, prior=TempoPrior(centre_bpm=70.0))
    assert np.median(refine_path(sal, path)) == pytest.approx(140, rel=0.02)
    assert np.median(refine_path(sal, viterbi_tempo(sal, prior=None))) == pytest.approx(140, rel=0.02)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"centre_bpm": 0.0}, "centre_bpm"),
        ({"width_octaves": -1.0}, "width_octaves"),
        ({"weight": np.nan}, "weight"),
    ],
)
def test_bad_tempo_prior(kwargs, match):
    from ictus.music.tempo import TempoPrior

    with pytest.raises(ParameterError, match=match):
        TempoPrior(**kwargs)


def test_cli_scores_a_short_clip_on_all_its_beats(shared_data, capsys):
    from ictus.cli.main import main

    folder = shared_data / "beats_madmom_sample"
    assert main(["beats", str(folder / "sample.wav"), "--reference", str(folder / "sample.beats")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "reference ends before 5 s" in out and "sample.wav: 2.8 s" in out
    # shorter than the tempo window: an honest, low confidence, said as a warning line
    assert "shorter than the 8-s tempo window" in out


def test_numpy_front_end_matches_librosa():
    import librosa

    from ictus.music.features import chroma_filters, mel_filters, spectral_features

    np.testing.assert_allclose(mel_filters(), librosa.filters.mel(sr=22050, n_fft=1024, n_mels=64), atol=1e-8)
    np.testing.assert_allclose(chroma_filters(), librosa.filters.chroma(sr=22050, n_fft=1024), atol=1e-7)
    music = synthesise_demo(duration=4.0, sr=16000)  # also resampled to 22.05 kHz
    y = librosa.resample(y=music.y, orig_sr=16000, target_sr=22050, res_type="soxr_mq")
    power = np.abs(librosa.stft(y=y, n_fft=1024, hop_length=512)) ** 2
    mel_db = librosa.power_to_db(librosa.feature.melspectrogram(S=power, sr=22050, n_fft=1024, n_mels=64))
    ref = np.pad(np.maximum(np.diff(mel_db, axis=1), 0), ((0, 0), (3, 0)))[:, : mel_db.shape[1]].mean(axis=0)
    feats = spectral_features(music.y, 16000, block_frames=7)  # several blocks, both edges
    np.testing.assert_allclose(feats.onset, ref, atol=1e-4)
    chroma = librosa.feature.chroma_stft(S=power, sr=22050, n_fft=1024, hop_length=512, tuning=0.0)
    np.testing.assert_allclose(feats.chroma, chroma, atol=1e-5)


def test_tempo_sections_cut_at_jumps_and_fast_glides_only():
    from ictus.music.octave import tempo_sections

    times = np.arange(80) * 0.5  # 40 s of 0.5-s windows, a beat every 0.5 s
    steady = np.full(80, 40)
    assert tempo_sections(steady, times, times, bins_per_octave=36) == [(-np.inf, np.inf)]
    slow = np.round(np.linspace(30, 50, 80)).astype(int)  # 0.55 octave over 40 s: no cut
    assert len(tempo_sections(slow, times, times, bins_per_octave=36)) == 1
    jump = np.r_[np.full(40, 40), np.full(40, 60)]
    assert tempo_sections(jump, times, times, bins_per_octave=36) == [(-np.inf, 19.75), (19.75, np.inf)]
    late = np.r_[np.full(74, 40), np.full(6, 60)]  # the last section has 6 beats (< 16): merged
    assert len(tempo_sections(late, times, times, bins_per_octave=36)) == 1


def test_beats_follow_rubato_where_nothing_sounds_between_them(monkeypatch):
    """Legato strings with rubato and weak off-beats are placed with the loose tempo constraint, and no worse than
    with the rigid one (the gain is measured on the development set: benchmarks/results/bench_beats.md); beats
    with strong off-beats between them keep the rigid one."""
    import ictus.music.beats as mb
    from ictus.music.styles import synthesise_style

    music = synthesise_style(
        style="strings", meter="3/4", tempo=70.0, rubato=0.06, duration=24.0, random_state=42
    )
    loose = track_beats(y=music.y, sr=music.sr)
    assert (
        loose.metadata["tightness"] == mb.LOOSE_TIGHTNESS
        and loose.metadata["subdivision_ratio"] < mb.LOOSE_BELOW
    )
    monkeypatch.setattr(mb, "LOOSE_BELOW", 0.0)
    rigid = track_beats(y=music.y, sr=music.sr)
    assert rigid.metadata["tightness"] == 400.0
    f_loose = evaluate_beats(music.beats.times, loose.times)["f_measure"]
    f_rigid = evaluate_beats(music.beats.times, rigid.times)["f_measure"]
    assert f_loose >= f_rigid >= 0.9
    monkeypatch.undo()
    # the rule itself, on an onset envelope: beats every 20 frames, off-beats halfway of strength 0.9 or 0.2
    from ictus.music.beats import _place_beats

    n, fps = 1200, 22050 / 512
    times, bpm = np.arange(0, n / fps, 0.5), np.full(int(n / fps / 0.5) + 1, 60 * fps / 20)
    for off, loosened in ((0.9, False), (0.2, True)):
        onset = np.zeros(n)
        onset[5::20], onset[15::20] = 1.0, off
        frames = np.arange(5, n, 20)
        placed, ratio, used = _place_beats(onset, frames, bpm[: times.size], times, fps, 400.0)
        assert ratio == pytest.approx(off) and (used == mb.LOOSE_TIGHTNESS) == loosened
        np.testing.assert_array_equal(placed, frames)  # a steady pulse is placed the same either way


@pytest.mark.parametrize(
    ("gain", "ratio", "compound", "bpm", "expected"),
    [
        (0.7, 0.5, 0.0, 70.0, True),  # off-beats as onsets
        (0.7, 0.0, -0.08, 55.0, True),  # sparse off-beats (a median of 0) but the beats divide in two
        (0.7, 0.0, 0.0, 70.0, False),  # silent off-beats
        (0.4, 0.5, -0.08, 70.0, False),  # the bars do not say so clearly enough
        (0.7, 0.5, -0.08, 100.0, False),  # 200 BPM: beaten in two
    ],
)
def test_doubling_by_the_bars_table(gain, ratio, compound, bpm, expected):
    from ictus.music.beats import doubles_by_bars

    fit = {"bar_fit_gain": gain, "double_ratio": ratio, "compound": compound}
    assert doubles_by_bars(fit, bpm) is expected


def test_legato_two_four_is_beaten_per_beat_not_per_bar():
    """Legato strings in 2/4 at 140 BPM: the tempo path follows the bars (70 BPM); the beats at twice its tempo fit
    a 2-beat bar far better, so they are the beat ("doubled (bars)"), and the meter is 2/4."""
    import ictus.music.beats as mb
    from ictus.music.styles import synthesise_style

    music = synthesise_style(style="strings", meter="2/4", tempo=140.0, duration=24.0, random_state=7)
    beats = track_beats(y=music.y, sr=music.sr)
    evidence = beats.metadata["octave_evidence"][0]
    assert beats.metadata["octave"] == "doubled (bars)" and evidence["bar_fit_gain"] >= mb.BAR_FIT_DOUBLE
    assert beats.metadata["median_bpm"] == pytest.approx(140.0, rel=0.03)
    assert beats.metadata["time_signature"] == "2/4"
    assert evaluate_beats(music.beats.times, beats.times)["cmlt"] >= 0.95
