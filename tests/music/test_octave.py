"""The tempo-octave decision: octave-apart sections put on one level, beats that divide in three or in two never
halved, a level allowed by the piece's tempo rather than its slowest window."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.music import octave
from ictus.music.beats import track_beats
from ictus.music.octave import compound_strength, octave_choice, unify_octaves
from ictus.music.tempo import TempoPrior

FPS = 22050 / 512
TIMES = np.arange(0.0, 30.0, 0.5)
HALVES = [(-np.inf, 15.0), (15.0, np.inf)]


@pytest.mark.parametrize(
    ("first", "second", "choices", "prior", "expected"),
    [
        (166.0, 83.0, ["path", "path"], TempoPrior(), ["halved", "path"]),  # 83 is nearer the prior's 90 BPM
        (70.0, 140.0, ["path", "path"], TempoPrior(), ["path", "halved"]),
        (50.0, 100.0, ["path", "path"], TempoPrior(), ["doubled", "path"]),
        (166.0, 83.0, ["path", "path"], TempoPrior(centre_bpm=160.0), ["path", "doubled"]),
        (
            80.0,
            80.0,
            ["path", "halved"],
            TempoPrior(),
            ["path", "path"],
        ),  # the halving made them an octave apart
        (120.0, 90.0, ["path", "path"], TempoPrior(), ["path", "path"]),  # a real tempo change (×0.75)
        (100.0, 45.0, ["path", "path"], TempoPrior(), ["path", "path"]),  # 2.2: beyond the 8 % tolerance
        (
            150.0,
            150.0,
            ["thirded", "path"],
            TempoPrior(),
            ["thirded", "path"],
        ),  # a third halved is not a level
    ],
)
def test_unify_octaves_table(first, second, choices, prior, expected):
    bpm = np.where(TIMES < 15.0, first, second)
    factor = np.array([octave._FACTOR[choices[0] if t < 15.0 else choices[1]] for t in TIMES])
    out = unify_octaves(bpm, TIMES, HALVES, choices, factor, prior=prior)
    assert out == expected
    # the factor follows the choices: each section's tempo is now at its chosen level
    for (a, b), choice in zip(HALVES, out, strict=True):
        win = (TIMES >= a) & (TIMES < b)
        assert np.all(factor[win] == octave._FACTOR[choice])


def test_unify_octaves_without_prior_moves_the_shorter_section_and_records_it():
    sections = [(-np.inf, 10.0), (10.0, np.inf)]
    bpm = np.where(TIMES < 10.0, 80.0, 160.0)
    evidence = [{}, {}, {}]
    out = unify_octaves(bpm, TIMES, sections, ["path", "path"], np.ones(TIMES.size), evidence=evidence)
    assert out == ["doubled", "path"]
    assert evidence[1] == {"octave_unified": 2.0} and evidence[2] == {}


def test_octave_glide_in_a_steady_piece_is_beaten_at_one_level():
    """84 BPM throughout; for its first 15 s the eighth notes are as strong as the beats, so the tempo path runs at
    168 there and at 84 after: one tempo at two levels, beaten at one (the one nearer the conducting prior)."""
    n = int(30 * FPS)
    onset = np.zeros(n)
    period = 60.0 / 84.0 * FPS
    for f in np.arange(10, n - period, period):
        onset[round(f)] = 1.0
        if f < 15 * FPS:
            onset[round(f + period / 2)] = 1.0
    beats = track_beats(onset_envelope=onset)
    assert beats.metadata["octave"] == "halved+path"
    assert beats.metadata["octave_evidence"][1]["octave_unified"] == 0.5
    ibi = np.diff(beats.times)
    first, last = np.median(ibi[beats.times[1:] < 13.0]), np.median(ibi[beats.times[1:] > 17.0])
    assert first == pytest.approx(60.0 / 84.0, rel=0.03) and last == pytest.approx(60.0 / 84.0, rel=0.03)


def _pulses(
    n_beats: int, period: int, weak: float, inside: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """An onset envelope with beats every ``period`` frames, every other one ``weak``, and onsets of strength 0.4
    at the fractions ``inside`` of each beat, over a noise floor (so that the weak beats are not isolated clicks:
    an accented metronome is never halved); returns (onset, beat frames)."""
    frames = np.arange(n_beats) * period + 5
    onset = 0.3 * np.random.default_rng(1).random(frames[-1] + period)
    onset[frames[0::2]] = 1.0
    onset[frames[1::2]] = weak
    for frac in inside:
        onset[frames + round(frac * period)] = 0.4 * np.where(np.arange(n_beats) % 2 == 0, 1.0, weak)
    return onset, frames


@pytest.mark.parametrize(
    ("inside", "expected"),
    [((1 / 3, 2 / 3), "path"), ((0.5,), "path"), ((0.25, 0.5, 0.75), "path"), ((), "halved")],
)
def test_divided_beats_are_not_halved(inside, expected):
    """Every other beat weak: bare beats (nothing inside them: subdivisions of a slower beat) are halved, but beats
    that divide in three (dotted quarters of 6/8, whose weak beat is the bar's second) or in two (beats with a
    subdivision of their own) are kept."""
    onset, frames = _pulses(40, 24, 0.4, inside)
    choice, _, evidence = octave_choice(onset, frames, None, True, None)
    assert choice == expected
    divided = evidence["compound"] >= octave.COMPOUND_MIN or evidence["compound"] <= -octave.DIVIDED_MIN
    assert divided == (expected == "path")


@pytest.mark.parametrize(
    ("prefer", "compound", "expected"),
    [
        (None, None, "path"),  # its own beats divide in two
        (None, 0.0, "halved"),  # the piece's beats (measured per section) do not
        ("path", None, "path"),
        ("halved", None, "halved"),  # a halved piece's section is not moved back: the rule keeps levels
    ],
)
def test_divided_rule_keeps_a_level_and_takes_the_piece_compound(prefer, compound, expected):
    onset, frames = _pulses(40, 24, 0.3, (0.5,))
    choice, _, evidence = octave_choice(onset, frames, None, True, None, prefer=prefer, compound=compound)
    assert choice == expected
    assert evidence["compound"] == (compound if compound is not None else compound_strength(onset, frames))


def test_piece_compound_is_the_least_divided_section():
    """A sudden change with one section tracked at the subdivision level (bare pulses) and the other at the beat
    (strong eighths inside): the piece counts as divided only if every section is."""
    bare, _ = _pulses(30, 14, 0.3, ())
    divided, _ = _pulses(30, 20, 0.3, (0.5,))
    onset = np.concatenate([bare[: 30 * 14], divided[: 30 * 20]])
    frames = np.concatenate([np.arange(30) * 14 + 5, 30 * 14 + np.arange(30) * 20 + 5])
    bounds = [(0, 30 * 14), (30 * 14, onset.size)]
    each = [compound_strength(onset[a:b], frames[(frames >= a) & (frames < b)] - a) for a, b in bounds]
    assert each[0] > -octave.DIVIDED_MIN >= each[1]
    assert octave.sectionwise_compound(onset, frames, bounds) == max(each)
    assert octave.sectionwise_compound(onset, frames, bounds[1:]) == each[1]


@pytest.mark.parametrize(
    ("inside", "sign"),
    [((1 / 3, 2 / 3), 1), ((0.5,), -1), ((0.25, 0.5, 0.75), -1)],
)
def test_compound_strength_sign(inside, sign):
    onset, frames = _pulses(20, 24, 1.0, inside)
    assert np.sign(compound_strength(onset, frames)) == sign


def test_compound_strength_is_zero_without_anything_inside_the_beats_or_without_beats():
    frames = np.arange(20) * 24 + 5
    onset = np.zeros(frames[-1] + 24)
    onset[frames] = 1.0
    assert abs(compound_strength(onset, frames)) < 1e-9  # nothing inside: no amplified noise
    assert compound_strength(onset, frames[:3]) == 0.0  # too few beats
    assert compound_strength(np.zeros(500), frames) == 0.0  # silent beats


def test_halving_is_allowed_by_the_median_tempo_not_the_slowest_window():
    """A rubato pulse of 84 ± 16 BPM whose every other beat is weak is halved to ~42 BPM, although its slowest
    windows would be below min_bpm (40) halved: the level is the piece's, not its slowest moment's."""
    n = int(30 * FPS)
    t = np.arange(n) / FPS
    phase = np.cumsum((84.0 + 16.0 * np.sin(2 * np.pi * t / 16.0)) / 60.0 / FPS)
    idx = np.flatnonzero(np.diff(np.floor(phase)) > 0) + 1
    onset = 0.15 * np.random.default_rng(0).random(n)
    onset[idx[0::2]] += 1.0
    onset[idx[1::2]] += 0.3
    beats = track_beats(onset_envelope=onset)
    assert beats.metadata["octave"].startswith("halved")
    assert beats.metadata["median_bpm"] == pytest.approx(42.0, rel=0.1)
    assert beats.tempo_bpm.min() < 40.0 * 0.98  # what the old every-window rule refused


def test_ictus_beats_prints_every_rule_with_the_thresholds_in_use():
    from types import SimpleNamespace

    from ictus.cli.beats import describe_octave
    from ictus.music import beats as tracker

    meta = {
        "octave": "halved+path",
        "octave_evidence": [{"parity_ratio": 1.0}, {"parity_ratio": 1.0, "octave_unified": 0.5}, {}],
        "octave_sections": [[-np.inf, 14.6], [14.6, np.inf]],
        "tempo_moves": [[16.25, 23.5, 1.5]],
    }
    text = describe_octave(SimpleNamespace(metadata=meta))
    assert text.startswith("octave decision: halved+path (piece: parity ratio 1.00; section start–14.6 s: ")
    assert "octave unified 0.50" in text and "section 14.6 s–end: too few beats to check" in text
    for value in (
        octave.COMPOUND_MIN,
        octave.DIVIDED_MIN,
        tracker.BAR_FIT_DOUBLE,
        octave.DOUBLE_THRESHOLD,
        octave.HALVE_THRESHOLD,
    ):
        assert f"{value:.2f}" in text
    assert f"±{100 * octave.OCTAVE_TOLERANCE:.0f} %" in text
    assert f">= {octave.MIN_SECTION_BEATS} beats or >= {octave.MIN_SECTION_SECONDS:.0f} s" in text
    from ictus.music import tempo

    assert "tempo path moved x1.50 at 16.2–23.5 s" in text
    assert f"for >= {tempo.HEMIOLA_MIN_S:.0f} s its salience is <= {tempo.HEMIOLA_PATH:.2f}" in text
    assert f"3:2 or 2:3 of it >= {tempo.HEMIOLA_ALT:.2f}" in text


@pytest.mark.parametrize(
    ("bpm", "previous", "levels", "prefer", "expected"),
    [
        (142.0, 88.0, ["path", "halved"], "path", "halved"),  # ×1.61 up: the halved level is ×0.81
        (123.0, 88.0, ["path", "halved"], "path", "path"),  # ×1.4: a tempo change, not a level change
        (142.0, 88.0, ["path"], "path", "path"),  # halving not allowed here
        (142.0, None, ["path", "halved"], "path", "path"),  # the first section has nothing to be near
        (100.0, 62.0, ["path", "halved", "doubled"], "halved", "halved"),  # halved is ×0.81 already: kept
        (50.0, 160.0, ["path", "halved", "doubled"], "path", "doubled"),  # ×0.31 down: doubled is ×0.63
        (200.0, 160.0, ["path", "halved"], "halved", "path"),  # halved is ×0.63, the path ×1.25: back to it
    ],
)
def test_nearest_level_favours_the_smaller_tempo_change_beyond_three_to_two(
    bpm, previous, levels, prefer, expected
):
    assert octave.nearest_level(bpm, previous, levels, prefer=prefer) == expected


def test_nearest_level_threshold_is_three_to_two():
    """The move is favoured exactly where the section's tempo is more than 3:2 off the previous one."""
    assert octave.nearest_level(88.0 * 1.49, 88.0, ["path", "halved"], prefer="path") == "path"
    assert octave.nearest_level(88.0 * 1.51, 88.0, ["path", "halved"], prefer="path") == "halved"
    assert octave.nearest_level(88.0 / 1.51, 88.0, ["path", "doubled"], prefer="path") == "doubled"


@pytest.mark.parametrize(
    ("inside", "fast_path", "expected"),
    [
        ((), True, "halved"),  # fast bare beats, weak ones at 0.7: subdivisions of a slower beat
        ((), False, "path"),  # the same at a moderate tempo: 0.7 is above the usual halving threshold
        ((0.5,), True, "path"),  # fast beats with their own subdivision are beats
        ((1 / 3, 2 / 3), True, "path"),  # fast beats in threes too
    ],
)
def test_fast_bare_beats_are_halved_on_weaker_evidence(inside, fast_path, expected):
    onset, frames = _pulses(40, 12, 0.7, inside)
    ratio = octave.parity_ratio(onset, frames)[0]
    assert octave.HALVE_THRESHOLD < ratio < octave.BARE_HALVE_THRESHOLD  # the case the rule is for
    choice, _, evidence = octave_choice(onset, frames, None, True, None, fast_path=fast_path)
    assert choice == expected
    assert ("halve_below" in evidence) == (fast_path and not inside)


def test_tempo_sections_keep_a_slow_section_that_is_long_in_seconds():
    """After a change to a slow tempo, 12 s hold only 12 beats: cut on their own (they span over
    MIN_SECTION_SECONDS), not merged into the other section, whose level they would then take; a short stretch
    (under 16 beats and under the span) is still merged."""
    from ictus.music.octave import tempo_sections

    times = np.arange(48) * 0.5  # 24 s of 0.5-s windows
    path = np.r_[np.full(24, 60), np.full(24, 40)]  # a jump of 0.56 octave at 12 s
    beat_times = np.r_[np.arange(0.0, 12.0, 0.5), np.arange(12.0, 24.0, 1.0)]  # 24 beats, then 12 beats
    assert beat_times[beat_times >= 12].size < octave.MIN_SECTION_BEATS
    assert tempo_sections(path, times, beat_times, bins_per_octave=36) == [(-np.inf, 11.75), (11.75, np.inf)]
    assert len(tempo_sections(path, times, beat_times, bins_per_octave=36, min_seconds=np.inf)) == 1
    short = np.r_[np.full(40, 60), np.full(8, 40)]  # 4 beats over 4 s after the jump: merged
    beats_short = np.r_[np.arange(0.0, 20.0, 0.5), np.arange(20.0, 24.0, 1.0)]
    assert len(tempo_sections(short, times, beats_short, bins_per_octave=36)) == 1


@pytest.mark.parametrize(
    ("piece_level", "expected"), [("path", "path"), ("halved", "halved"), (None, "halved")]
)
def test_divided_beats_kept_unless_the_whole_piece_was_halved(piece_level, expected):
    """A section favoured towards halving only by the nearer-tempo hysteresis (``prefer="halved"``) keeps beats
    that divide in two at the path's level; a section of a piece that was halved as a whole stays halved."""
    onset, frames = _pulses(40, 24, 0.3, (0.5,))
    assert compound_strength(onset, frames) <= -octave.DIVIDED_MIN
    choice, _, _ = octave_choice(onset, frames, None, True, None, prefer="halved", piece_level=piece_level)
    assert choice == expected


def test_halvable_bounds_skip_sections_too_slow_to_halve_and_empty_ones():
    times = np.arange(0.0, 30.0, 0.5)
    bpm = np.where(times < 10, 100.0, np.where(times < 20, 70.0, 120.0))
    sections = [(-np.inf, 10.0), (10.0, 20.0), (20.0, np.inf)]
    bounds = [(0, 430), (430, 861), (861, 1292)]
    assert octave.halvable_bounds(sections, bounds, bpm, times, 40.0) == [(0, 430), (861, 1292)]
    assert octave.halvable_bounds(sections, bounds, bpm, times, 30.0) == bounds
    assert octave.halvable_bounds([(40.0, 50.0)], [(0, 10)], bpm, times, 40.0) == []  # no window inside


def test_an_accented_metronome_is_halved_only_without_the_metronome_exception():
    """Pulses, every other one weak, over a low noise floor (the weak ones stand out 8× above it): a metronome's for
    the off-line check, halved when the caller has no timbre to tell (the live tracker: ``standout_threshold=inf``)."""
    frames = np.arange(40) * 24 + 5
    onset = 0.05 * np.random.default_rng(2).random(frames[-1] + 24)
    onset[frames[0::2]], onset[frames[1::2]] = 1.0, 0.4
    assert octave_choice(onset, frames, None, True, None)[0] == "path"
    choice, strong, _ = octave_choice(onset, frames, None, True, None, standout_threshold=np.inf)
    assert (choice, strong) == ("halved", 0)
