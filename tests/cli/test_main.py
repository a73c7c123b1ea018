import subprocess
import sys

import pytest

from ictus.cli.main import COMMAND_MODULES, main

HEAVY = (
    "scipy",
    "numpy",
    "librosa",
    "matplotlib",
    "sklearn",
    "hmmlearn",
    "soundfile",
    "dask",
    "distributed",
    "pyarrow",
    "pybullet",
    "rosbags",
)


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in (
        "simulate",
        "preprocess",
        "plot",
        "learn",
        "benchmark",
        "batch",
        "beats",
        "conduct",
        "live",
        "info",
        "serve",
        "demo",
        "robot",
    ):
        assert name in out
    assert len(COMMAND_MODULES) == 13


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


@pytest.mark.parametrize(
    "argv, match",
    [
        (
            ["simulate", "--no-such-option"],
            "error: no such option: --no-such-option (see 'ictus simulate --help')",
        ),
        (["simulate"], "error: missing option '--out'"),
        (["simulate", "--out", "x.npz", "--bars", "abc"], "error: invalid value for '--bars'"),
        (["no-such-command"], "error: no such command 'no-such-command'"),
    ],
)
def test_usage_errors_are_one_error_line(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(match), err


@pytest.mark.parametrize("sig, code, name", [("SIGINT", 130, "Ctrl+C"), ("SIGTERM", 143, "SIGTERM")])
def test_signals_exit_130_and_143_with_one_line_and_no_output(tmp_path, sig, code, name):
    import os
    import signal

    script = (
        "import sys, time\n"
        "import ictus.simulate\n"
        "def slow(**_):\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
        "ictus.simulate.simulate = slow\n"
        "from ictus.cli.main import main\n"
        f"sys.exit(main(['simulate', '--out', {str(tmp_path / 'o.npz')!r}, '--truth', {str(tmp_path / 't.csv')!r}]))\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "ready"
    os.kill(proc.pid, getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code
    assert err.splitlines() == [f"error: interrupted ({name}); nothing half-written was left behind"]
    assert list(tmp_path.iterdir()) == []


def test_markup_in_a_file_name_is_printed_literally(tmp_path, capsys):
    for name in ("take[/b].csv", "take[live].csv", "take[bold red]x.csv"):
        assert main(["info", str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert err == f"error: {tmp_path / name}: no such file\n", err


def test_help_is_clean_and_not_wrapped_when_piped(capsys):
    assert main(["preprocess", "--help"]) == 0
    out = capsys.readouterr().out
    assert "Usage: ictus preprocess [OPTIONS] RECORDING" in out and "{recording}" not in out
    assert "<bool>" not in out and "[default: 200]" in out
    line = next(ln for ln in out.splitlines() if "--normalisation" in ln)
    assert line.rstrip().endswith("[default: cycle-mean]")  # one line per option, however long
    assert main(["simulate", "--help"]) == 0
    out = capsys.readouterr().out
    for name in ("--bpm", "--sample-rate", "--meter", "--seed", "--out"):
        assert name in out
    assert "--tempo" not in out and " -p," not in out
