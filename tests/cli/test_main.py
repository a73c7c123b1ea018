import subprocess
import sys

import pytest

from ictus.cli.main import COMMAND_MODULES, main

HEAVY = ("scipy", "numpy", "librosa", "matplotlib", "sklearn", "hmmlearn", "soundfile", "pybullet", "rosbags")


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in (
        "simulate",
        "preprocess",
        "plot",
        "learn",
        "benchmark",
        "beats",
        "conduct",
        "info",
        "serve",
        "demo",
        "robot",
    ):
        assert name in out
    assert len(COMMAND_MODULES) == 11


def test_help_imports_no_heavy_library():
    code = (
        "import sys; from ictus.cli.main import main; "
        "rc = main(['--help']); "
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("ictus ")


@pytest.mark.parametrize("verbose", [False, True])
def test_library_errors_become_one_line_and_exit_2(tmp_path, capsys, verbose):
    missing = tmp_path / "missing.npz"
    argv = [*(["--verbose"] if verbose else []), "preprocess", str(missing), "--out", str(tmp_path / "g.npz")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "missing.npz" in err
    assert ("Traceback" in err) is verbose
    assert not (tmp_path / "g.npz").exists()


def test_usage_errors_exit_2(capsys):
    assert main(["simulate", "--no-such-option"]) == 2
