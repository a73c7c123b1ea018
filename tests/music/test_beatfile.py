"""Beat files: one time per line or 'time beat_in_bar', comments, atomic writing, clear format errors."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import FormatError
from ictus.music.beatfile import read_beats, write_beats
from ictus.music.types import Beats


def test_reads_madmom_beats_with_comment(shared_data):
    beats = read_beats(shared_data / "beats_madmom_sample" / "sample.beats")
    np.testing.assert_array_equal(beats.times, [0.0913, 0.7997, 1.4806, 2.1478])
    np.testing.assert_array_equal(beats.beat_in_bar, [1, 2, 3, 4])
    assert beats.source == "file" and beats.confidence == 1.0 and beats.metadata["has_beat_in_bar"]


def test_reads_gtzan_labels_and_mir_eval_times(shared_data):
    gtzan = read_beats(shared_data / "beats_gtzan_country" / "gtzan_country_00000.beats")
    assert gtzan.n_beats == 43 and gtzan.meter == 4
    assert gtzan.beat_in_bar[:5].tolist() == [1, 2, 3, 4, 1]
    est = read_beats(shared_data / "beats_mir_eval" / "est00.txt", meter=3)  # starts with '# A comment'
    assert not est.metadata["has_beat_in_bar"]
    assert est.beat_in_bar[:4].tolist() == [1, 2, 3, 1]
    first = (shared_data / "beats_mir_eval" / "est00.txt").read_text().splitlines()[1]
    assert est.times[0] == pytest.approx(float(first))


def test_layouts_and_round_trip(tmp_path):
    src = tmp_path / "mine.txt"
    src.write_text("# my beats\n\n0.5\n1.0  # trailing comment\n1.5,\n2.0\n")
    beats = read_beats(src, meter=2)
    assert beats.times.tolist() == [0.5, 1.0, 1.5, 2.0]
    assert beats.beat_in_bar.tolist() == [1, 2, 1, 2]
    out = write_beats(tmp_path / "sub" / "out.txt", beats, header="written by a test")
    assert out.read_text().splitlines()[:2] == ["# written by a test", "0.500000\t1"]
    again = read_beats(out, meter=2)
    np.testing.assert_allclose(again.times, beats.times, atol=1e-6)
    np.testing.assert_array_equal(again.beat_in_bar, beats.beat_in_bar)
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["out.txt"]  # no temporary left


def test_user_beats_are_honoured_exactly(tmp_path):
    times = np.cumsum(np.full(9, 0.613)) + 0.0123456
    beats = Beats(times=times, beat_in_bar=np.array([3, 4, 1, 2, 3, 4, 1, 2, 3]), meter=4)
    again = read_beats(write_beats(tmp_path / "b.beats", beats))
    np.testing.assert_allclose(again.times, times, atol=5e-7)
    assert again.beat_in_bar.tolist() == beats.beat_in_bar.tolist()


def test_larger_labels_raise_the_meter(tmp_path):
    path = tmp_path / "waltz.beats"
    path.write_text("0.1\t1\n0.6\t2\n1.1\t3\n1.6\t1\n")
    assert read_beats(path, meter=2).meter == 3


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "holds no beat times"),
        ("# only a comment\n", "holds no beat times"),
        ("0.5\nabc\n", "line 2: 'abc' is not 'time"),
        ("0.5\n0.4\n", "must increase; beat 2"),
        ("0.5\n0.5\n", "must increase"),
        ("0.5 1\n1.0\n", "some lines have a beat_in_bar"),
        ("0.5 1\n1.0 2.5\n", "beat_in_bar of beat 2 is 2.5"),
        ("0.5 0\n", "beat_in_bar of beat 1 is 0"),
        ("-0.5\n1.0\n", "negative time"),
        ("0.5\ninf\n", "not finite"),
    ],
)
def test_bad_beat_files(tmp_path, text, match):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(FormatError, match=match):
        read_beats(path)


def test_binary_file_is_a_format_error(tmp_path):
    path = tmp_path / "song.wav"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(FormatError, match="not a text beat file"):
        read_beats(path)
