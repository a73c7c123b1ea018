"""Readers open only regular files: a FIFO or a device is refused instead of blocking for ever."""

import os

import pytest

from ictus.errors import FormatError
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
