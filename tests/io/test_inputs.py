"""Readers open only regular files: a FIFO or a device is refused instead of blocking for ever."""

import os

import pytest

from ictus.errors import FormatError, ParameterError
from ictus.io.inputs import require_file


def test_regular_missing_folder_and_fifo(tmp_path):
    (tmp_path / "a.txt").write_text("x")
    assert require_file(tmp_path / "a.txt") == tmp_path / "a.txt"
    with pytest.raises(FormatError, match="b.wav: no such audio file"):
        require_file(tmp_path / "b.wav", "audio file")
    with pytest.raises(FormatError, match="is a folder; give a file"):
        require_file(tmp_path)
    os.mkfifo(tmp_path / "f.wav")
    with pytest.raises(FormatError, match="not a regular file"):
        require_file(tmp_path / "f.wav")


@pytest.mark.parametrize("bad", [-1, None, 1.5, b"x.wav", ["a.wav"]])
def test_a_path_that_is_not_a_path_is_a_parameter_error(bad):
    # load_audio(-1) and the other readers raised pathlib's bare TypeError (found by the bad-input sweep)
    from ictus.io.npz import load_any
    from ictus.io.readers import read_recording
    from ictus.learn.gesture import GeneralisedGesture
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats

    for reader in (require_file, load_audio, load_any, GeneralisedGesture.load, read_beats, read_recording):
        with pytest.raises(ParameterError, match=r"must be a path \(str or os.PathLike\)"):
            reader(bad)
