"""What kind of ictus input a file is, from its first bytes, and which command reads it — for the hint in an
error when a file is passed where another kind belongs (gestures.npz to ``conduct --gesture``, a take to
``plot`` …) and for ``ictus info``.
"""

from __future__ import annotations

import os
import stat
import zipfile
from pathlib import Path

#: kind → (what it is, what it is for)
KINDS = {
    "recording": ("an ictus recording (.npz, from ictus simulate or a reader)",
                  "input of ictus preprocess, learn, plot and info"),
    "gestures": ("ictus gestures (.npz, from ictus preprocess)", "input of ictus learn and ictus plot"),
    "gesture": ("a learned gesture (.json, from ictus learn)",
                "input of ictus conduct --gesture and plot --gesture"),
    "audio": ("an audio file", "input of ictus beats and ictus conduct"),
    "take": ("a motion-capture take", "input of ictus preprocess (or learn), info"),
    "json": ("a JSON document", "not an ictus gesture (benchmark results are read by ictus benchmark --from-json)"),
}  # fmt: skip
_AUDIO = (b"RIFF", b"fLaC", b"OggS", b"ID3", b"\xff\xfb", b"\xff\xf3", b"\xff\xf2", b"FORM")
_TAKE_SUFFIXES = (".csv", ".tsv", ".c3d", ".trc")


def sniff(path: str | os.PathLike) -> str | None:
    """The kind of ``path`` (a key of :data:`KINDS`), or ``None`` when it is none of them or unreadable."""
    p = Path(path)
    try:
        if not stat.S_ISREG(p.stat().st_mode):  # never open a FIFO or a device: it could block for ever
            return None
        with open(p, "rb") as fh:
            head = fh.read(4096)
    except (OSError, TypeError, ValueError):
        return None
    if head.startswith(b"PK\x03\x04"):
        import numpy as np

        try:
            with zipfile.ZipFile(p) as zf, zf.open("format.npy") as fh:
                tag = str(np.lib.format.read_array(fh, allow_pickle=False))
        except (KeyError, OSError, zipfile.BadZipFile, ValueError, EOFError):
            return None
        return {"ictus.gestures": "gestures", "ictus.recording": "recording"}.get(tag)
    if head.startswith(_AUDIO):
        return "audio"
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if text.startswith(b"{"):
        return "gesture" if b'"ictus.gesture"' in head else "json"
    if p.suffix.lower() in _TAKE_SUFFIXES or text.startswith((b"Format Version", b"NO_OF_FRAMES")):
        return "take"
    return None


def wrong_kind(path: str | os.PathLike, wanted: str) -> str:
    """`` (it is X: Y)`` for an error message, when ``path`` is a known kind other than ``wanted``; else ``""``."""
    kind = sniff(path)
    if kind is None or kind == wanted:
        return ""
    what, use = KINDS[kind]
    return f" ({Path(path).name} is {what}: {use})"
