"""The README's Quickstart runs verbatim, line by line, in a fresh folder after `make demo` (whose music it uses)."""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _block(title: str, lang: str) -> str:
    text = README.read_text(encoding="utf-8")
    section = text[text.index(title) :]
    return re.search(rf"```{lang}\n(.*?)```", section, re.S).group(1)


def _commands() -> list[str]:
    lines = [ln.split("  #")[0].strip() for ln in _block("## Quickstart", "bash").splitlines()]
    return [ln for ln in lines if ln and not ln.startswith("#")]


@pytest.fixture(scope="module")
def after_make_demo(tmp_path_factory):
    """A folder holding what `make demo` leaves that the Quickstart reads: out/demo/music/{demo_music.wav,true_beats.txt}."""
    import soundfile as sf

    from ictus.music.beatfile import write_beats
    from ictus.music.synth import synthesise_demo

    root = tmp_path_factory.mktemp("quickstart")
    music = root / "out" / "demo" / "music"
    music.mkdir(parents=True)
    piece = synthesise_demo(duration=30.0, random_state=0)  # what run_demo synthesises with its defaults
    sf.write(music / "demo_music.wav", piece.y, piece.sr)
    write_beats(
        music / "true_beats.txt", piece.beats, header="exact beat times of the synthesised demo music"
    )
    return root


def _env() -> dict[str, str]:
    bin_dir = str(Path(sys.executable).parent)  # what `source .venv/bin/activate` puts first on PATH
    return {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", "")}


@pytest.mark.slow
def test_quickstart_runs_verbatim(after_make_demo):
    commands = _commands()
    assert commands[0] == "source .venv/bin/activate" and len(commands) >= 9
    for line in commands[1:]:
        argv = shlex.split(line)
        assert argv[0] == "ictus", line
        if argv[1] == "serve":  # runs until Ctrl+C: it must print its URL and stop cleanly on SIGINT
            proc = subprocess.Popen(argv, cwd=after_make_demo, env=_env(), stdout=subprocess.PIPE, text=True)
            first = proc.stdout.readline()
            assert "http://127.0.0.1:" in first, first
            time.sleep(0.2)
            proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=30)
            assert proc.returncode == 130  # the README says so, as for every command
            continue
        done = subprocess.run(
            argv, cwd=after_make_demo, env=_env(), capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, f"{line}\n{done.stderr}"
        assert "Traceback" not in done.stderr and "warning:" not in done.stderr, done.stderr
    for made in ("rec.npz", "truth.csv", "take.csv", "gestures.npz", "fig4.png", "gesture.json", "traj.csv",
                 "report", "song/index.html", "song/conduct.mp4", "b.json", "bench"):  # fmt: skip
        assert (after_make_demo / made).exists(), made


@pytest.mark.slow
def test_python_example_runs_verbatim(after_make_demo, monkeypatch):
    monkeypatch.chdir(after_make_demo)
    namespace: dict = {}
    exec(compile(_block("From Python", "python"), "README.md", "exec"), namespace)
    perf = namespace["performance"]
    assert perf.beats.meter == namespace["gesture"].meter == 4
    assert (after_make_demo / "gesture.json").is_file()
