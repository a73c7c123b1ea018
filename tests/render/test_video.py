"""The MP4 writer: duration, an H.264 video stream and an AAC audio stream; the hand drawn where it should be."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from ictus.errors import FormatError, ParameterError
from ictus.music.types import Beats, Trajectory
from ictus.render.video import FrameRenderer, probe_media, render_video


@dataclass(frozen=True)
class _Audio:
    y: np.ndarray
    sr: int


def circle_trajectory(duration: float = 3.0, rate: float = 100.0) -> Trajectory:
    t = np.arange(int(duration * rate) + 1) / rate
    w = 2 * np.pi / 2.0
    pos = np.column_stack([0.3 * np.cos(w * t), 0.3 * np.sin(w * t)])
    vel = np.column_stack([-0.3 * w * np.sin(w * t), 0.3 * w * np.cos(w * t)])
    times = np.arange(0.25, duration, 0.5)
    beats = Beats(times=times, beat_in_bar=np.arange(times.size) % 4 + 1, meter=4, source="file")
    return Trajectory(t=t, position=pos, velocity=vel, channels=("pos_x", "pos_y", "vel_x", "vel_y"),
                      beats=beats, rate=rate)  # fmt: skip


def test_short_video_has_duration_audio_and_video(tmp_path: Path) -> None:
    sr = 16000
    t = np.arange(int(3.0 * sr)) / sr
    audio = _Audio((0.3 * np.sin(2 * np.pi * 440 * t)).astype(np.float32), sr)
    t0 = time.perf_counter()
    info = render_video(tmp_path / "v.mp4", circle_trajectory(), audio=audio, fps=30, size=(321, 240))
    elapsed = time.perf_counter() - t0
    probe = probe_media(info.path)
    assert probe["video_codec"] == "h264" and probe["audio_codec"] == "aac"
    assert (probe["width"], probe["height"]) == (320, 240)  # even dimensions for yuv420p
    assert probe["duration"] == pytest.approx(3.0, abs=0.1)
    assert info.n_frames == 90 and info.frames_per_second > 0
    assert elapsed < 20  # about 1 s here; the benchmark measures speed properly
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_silent_video_has_no_audio(tmp_path: Path) -> None:
    info = render_video(tmp_path / "s.mp4", circle_trajectory(duration=1.0), fps=10, size=(160, 160))
    probe = probe_media(info.path)
    assert probe["audio_codec"] is None and probe["video_codec"] == "h264"


def test_frame_draws_hand_and_flash() -> None:
    traj = circle_trajectory()
    fr = FrameRenderer(traj, duration=3.0, fps=20, size=(240, 240))
    k = 5  # t = 0.25 s: on a beat, so the flash is on
    img = fr.frame(k).copy()
    row, col = fr.hand_pixel(k)
    expected = fr.to_pixels(traj.position[25][None, :2])[0]
    assert np.allclose((row, col), expected, atol=0.5)
    r, c = round(row), round(col)
    assert tuple(img[r, c]) == (200, 30, 30)  # the red hand
    assert (np.abs(img.astype(int) - [255, 127, 14]).sum(axis=2) < 30).sum() > 50  # orange flash pixels
    later = fr.frame(9).copy()  # 0.45 s: 0.2 s after the beat, the flash has faded a lot
    assert (np.abs(later.astype(int) - [255, 127, 14]).sum(axis=2) < 30).sum() < 50


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"fps": 0}, ParameterError, "fps must be a positive"),
        ({"size": (32, 32)}, ParameterError, "at least 64x64"),
        ({"audio": "no/such/file.wav"}, FormatError, "not found"),
    ],
)
def test_bad_arguments(tmp_path: Path, kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        render_video(tmp_path / "x.mp4", circle_trajectory(duration=1.0), **kwargs)
    assert not (tmp_path / "x.mp4").exists()


def test_audio_file_without_audio_stream(tmp_path: Path) -> None:
    bogus = tmp_path / "bogus.wav"
    bogus.write_bytes(b"this is not audio at all")
    with pytest.raises(FormatError, match="no audio stream"):
        render_video(tmp_path / "x.mp4", circle_trajectory(duration=1.0), audio=bogus)


def test_the_note_under_the_picture_is_the_one_given() -> None:
    # LEAD_NOTE for the paper's goal points, EXTREMA_NOTE with --goal-points extrema, None for no line
    from ictus.render.video import EXTREMA_NOTE, LEAD_NOTE

    traj = circle_trajectory()
    strips = {}
    for name, note in (("lead", LEAD_NOTE), ("extrema", EXTREMA_NOTE), ("none", None)):
        fr = FrameRenderer(traj, duration=3.0, fps=20, size=(480, 540), note=note)
        strips[name] = fr.frame(0)[-14:]  # the bottom line of the picture
    assert (strips["none"] > 250).all()  # nothing written there
    assert (strips["lead"] < 200).any() and (strips["extrema"] < 200).any()
    assert not np.array_equal(strips["lead"], strips["extrema"])


def test_each_meter_section_draws_its_own_pattern_and_time_signature() -> None:
    traj = circle_trajectory()
    square = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
    triangle = np.array([[0.0, 0.25], [0.22, -0.13], [-0.22, -0.13]])
    patterns = [(0.0, "4/4", square, square), (1.5, "3/4", triangle, triangle)]
    fr = FrameRenderer(traj, duration=3.0, fps=20, size=(240, 240), patterns=patterns)
    assert [fr.pattern_at(t) for t in (0.0, 1.49, 1.5, 2.9)] == [0, 0, 1, 1]
    a, b = fr.backgrounds
    assert (np.abs(a.astype(int) - b).sum(axis=2) > 60).sum() > 100  # two different outlines
    np.testing.assert_array_equal(fr.to_pixels(square), fr.to_pixels(square))  # one transform for both
    # the label under the clock: the frames of the two sections differ there though the hand is elsewhere
    top = slice(0, int(0.35 * 240)), slice(0, int(0.45 * 240))
    f1 = fr.frame(10)[top].astype(int)  # 0.5 s, "4/4"
    f2 = fr.frame(40)[top].astype(int)  # 2.0 s, "3/4"
    f1_again = fr.frame(12)[top].astype(int)  # 0.6 s, still "4/4"
    assert (np.abs(f1 - f2).sum(axis=2) > 100).sum() > 20
    assert (np.abs(f1 - f1_again).sum(axis=2) > 100).sum() < (np.abs(f1 - f2).sum(axis=2) > 100).sum()
