"""Bad-input sweep: thousands of generated command-line and Python API cases over every ictus command.

Each CLI case runs ``ictus.cli.main.main(argv)`` in a fresh folder, with inputs drawn from a pool of good and
damaged files (FIFOs, folders, truncated/corrupt/tampered files, rich markup in names, wrong kinds, absurd
numbers …) and outputs drawn from good and impossible paths. A case *fails the sweep* when

- **traceback**: anything but one ``error:`` line on stderr when the exit code is 2, or a traceback at all;
- **partial output**: an unsuccessful run left any file (or temporary file) in its folder, or a successful
  one left a hidden temporary file;
- **hang**: it did not finish within the time limit (``--timeout``, 60 s), and again not when run once more,
  alone, with a ten times longer one (``--rerun-timeout``); a case that finishes on the re-run is a *long run*,
  judged like every other case and listed with its wall and CPU time;
- **crash**: the process died (a signal, no verdict);
- **exit code**: it ended with a code other than 0, 1 (batch: some job failed), 2, 130 or 143;
- **escape** (API cases): an exception outside :class:`ictus.errors.IctusError`.

Inputs are hashed before and after: the sweep also fails if any input changed. Every case runs in its own
forked child (its own folder, process group and stdout/stderr files, so what a C library prints is judged too,
and a hung case is killed without disturbing the others); the JSON records each case's CPU time next to wall
time and the machine's load average while the sweep ran.

    nice -n 10 python -m benchmarks.bad_input_sweep --cases 2000 --api 600 --jobs 2
    # → benchmarks/results/bad_input_sweep.json

A small, fast sample of the same generator runs in the test suite (``tests/cli/test_sweep_sample.py``).
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import random
import shutil
import signal
import sys
import tempfile
import time
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results" / "bad_input_sweep.json"
OK_CODES = {0, 1, 2, 130, 143}


# -- the pool of inputs ----------------------------------------------------------------------------------------
def build_inputs(root: Path) -> dict[str, list[Path]]:
    """Good and damaged inputs of every kind under ``root``; returns kind → paths (the good one first)."""
    import numpy as np
    import soundfile as sf

    from ictus.cli.main import main
    from ictus.io.readers import write_take
    from ictus.io.take import Take
    from ictus.learn.gesture import _checksum
    from ictus.simulate import simulate

    root.mkdir(parents=True, exist_ok=True)
    quiet = io.StringIO()
    with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
        assert (
            main(
                ["simulate", "--out", str(root / "rec.npz"), "--bars", "8", "--csv", str(root / "plain.csv")]
            )
            == 0
        )
        assert main(["preprocess", str(root / "rec.npz"), "--out", str(root / "gestures.npz")]) == 0
        assert main(["learn", str(root / "gestures.npz"), "--out", str(root / "gesture.json")]) == 0
    rec = simulate(model=2, subject=1, n_bars=6, random_state=1).recording
    names = [f"Hand:Marker{i}" for i in (1, 2, 3)] + [f"Chest:Marker{i}" for i in (1, 2, 3)]
    take = Take(
        marker_names=tuple(names), positions=np.concatenate([rec.hand, rec.chest], axis=1),
        sample_rate=rec.sample_rate, rigid_bodies={"Hand": tuple(names[:3]), "Chest": tuple(names[3:])},
    )  # fmt: skip
    motive = write_take(take, root / "take.csv", format="motive")
    qtm = write_take(take, root / "take.tsv", format="qualisys")
    c3d = write_take(take, root / "take.c3d", format="c3d")
    sr = 22050
    y = np.zeros(8 * sr, dtype=np.float32)
    times = np.arange(0.5, 7.9, 0.5)
    for k, t in enumerate(times):
        i = int(t * sr)
        y[i : i + 300] += (
            (1.0 if k % 4 == 0 else 0.5) * np.sin(np.arange(300) * 0.3) * np.exp(-np.arange(300) / 60)
        )
    sf.write(root / "song.wav", y, sr)
    (root / "song.beats").write_text("".join(f"{t:.4f}\t{k % 4 + 1}\n" for k, t in enumerate(times)))
    with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
        assert main(["conduct", str(root / "song.wav"), "--gesture", str(root / "gesture.json"), "--out",
                     str(root / "performance"), "--beats", str(root / "song.beats"), "--no-video", "--html"]) == 0  # fmt: skip
    bad = root / "bad"
    bad.mkdir()

    def put(name: str, data: bytes | str) -> Path:
        path = bad / name
        path.write_bytes(data if isinstance(data, bytes) else data.encode())
        return path

    rng = np.random.default_rng(0)
    noise = rng.integers(0, 256, 3000, dtype=np.uint8).tobytes()
    fifo = bad / "fifo.wav"
    os.mkfifo(fifo)
    (bad / "folder.npz").mkdir()
    gdoc = json.loads((root / "gesture.json").read_text())

    def tampered(name: str, **changes: Any) -> Path:
        doc = json.loads(json.dumps(gdoc))
        doc["gesture"].update(changes)
        doc["checksum"] = _checksum(doc["gesture"])
        return put(name, json.dumps(doc))

    def npz_with(name: str, **arrays: Any) -> Path:
        with np.load(root / "rec.npz") as npz:
            content = {k: npz[k] for k in npz.files}
        content.update(arrays)
        path = bad / name
        np.savez_compressed(path, **content)
        return path

    corrupt = bytearray((root / "rec.npz").read_bytes())
    corrupt[len(corrupt) // 2 : len(corrupt) // 2 + 64] = bytes(64)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (9 * 10**11,)}
    )
    import zipfile

    with zipfile.ZipFile(bad / "huge.npz", "w") as zf:
        zf.writestr("hand.npy", header.getvalue())
    text = motive.read_text()
    sf.write(bad / "loud.wav", y * np.float32(1e30), sr, subtype="FLOAT")
    common = [
        put("empty.bin", b""), put("noise.bin", noise), fifo, bad / "folder.npz", bad / "missing.file",
        put("take[bold][live].csv", text), put("deep.json", "[" * 100_000), put("nan.json", '{"a": NaN}'),
        put("bigint.json", '{"version": ' + "9" * 5000 + "}"),
    ]  # fmt: skip
    pool = {
        "recording": [root / "rec.npz", motive, qtm, c3d, root / "plain.csv",
                      npz_with("vector_rate.npz", sample_rate=np.array([100.0, 200.0])),
                      npz_with("string_meter.npz", meter=np.array("four")), npz_with("nan_meter.npz", meter=np.array(np.nan)),
                      npz_with("huge_values.npz", hand=np.load(root / "rec.npz")["hand"] * 1e300),
                      put("corrupt.npz", bytes(corrupt)), bad / "huge.npz", put("cr.csv", text[:500] + "\r" + text[500:]),
                      root / "gesture.json", root / "song.wav", root / "gestures.npz"],
        "gestures": [root / "gestures.npz", root / "rec.npz", root / "take.csv", root / "gesture.json"],
        "gesture": [root / "gesture.json", root / "gestures.npz", root / "rec.npz",
                    tampered("kp_beyond.json", keypoint_times=[0.1, 99.0]), tampered("periodic_null.json", periodic=None),
                    tampered("knots_zero.json", knots=[0.0] * len(gdoc["gesture"]["knots"])),
                    tampered("meter_huge.json", meter=2**62), put("newer.json", json.dumps({**gdoc, "version": 99}))],
        "audio": [root / "song.wav", bad / "loud.wav", put("garbage.mp3", b"\xff\xfb\x90\x00" + noise),
                  root / "rec.npz", root / "gesture.json"],
        "beats": [root / "song.beats", put("ms.beats", "".join(f"{t * 1000:.0f}\n" for t in times)),
                  put("us.beats", "".join(f"{t * 1e6:.0f}\n" for t in times)),
                  put("close.beats", "".join(f"{1 + k * 1e-6:.7f}\n" for k in range(20))),
                  put("beyond.beats", "".join(f"{100 + t:.3f}\n" for t in times)), put("one.beats", "6.0\n"),
                  put("text.beats", "one\ntwo\n")],
        "json": [put("bench.json", json.dumps({"results": [{"model": 1, "method": "m", "metric": "shape_rmse",
                                                            "mean": 1, "std": 0}]})),
                 put("bench_null.json", json.dumps({"results": [], "config": None})),
                 put("bench_str.json", json.dumps({"results": [1], "machine": "x", "reference": "y"}))],
        "performance": [root / "performance", root / "performance" / "targets.json", root / "gesture.json"],
        "player": [root / "performance", root, bad / "folder.npz"],
        "plan": [put("plan.csv", "kind,input,options\nlearn,../gestures.npz,\n"),
                 put("plan_bad.csv", "kind,input,options\nnope,x,--y\n"), put("plan.toml", "[[job]]\nkind = 1\n")],
    }  # fmt: skip
    return {
        kind: paths + ([] if kind in ("performance", "player") else common) for kind, paths in pool.items()
    }


# -- generated command lines -----------------------------------------------------------------------------------
NUMBERS = ["0", "-1", "1e9", "nan", "inf", "-inf", "1e-9", "abc", "", "3", "99999999999999999999", "0.5"]
OUTPUTS = {
    "npz": [
        "out.npz",
        "out.csv",
        "sub/dir/out.npz",
        "/proc/self/out.npz",
        "existing_dir",
        "afile/out.npz",
        "",
    ],
    "json": ["out.json", "out.npz", "/proc/self/out.json", "existing_dir", "afile/x.json"],
    "csv": ["out.csv", "out.txt", "/proc/self/out.csv", "existing_dir"],
    "png": ["fig.png", "fig.jpg", "/proc/self/fig.png", "existing_dir"],
    "md": ["out.md", "out.json", "/proc/self/o.md"],
    "beats": ["out.beats", "out.wav", "/proc/self/o.beats"],
    "dir": ["outdir", "", ".", "afile", "/proc/self/outdir", "afile/sub"],
}


def _commands(pool: dict[str, list[Path]]) -> dict[str, dict[str, Any]]:
    """For every command: its positional slot and its options, each with a good value first, then bad ones.

    ``must_fail`` commands (a server, a full benchmark or demo, a batch) always get a bad positional input, or
    one of the options in ``one_bad_of``, whose values are all bad: their valid runs are long or never end.
    """
    p = {k: [str(v) for v in vs] for k, vs in pool.items()}
    meters = ["4/4", "3/4", "6/8", "5/4", "7/8", "3/0", "4/4/4", "1", "four", "2"]
    return {
        "simulate": {"pos": None, "opts": {"--out": ["out.npz", *OUTPUTS["npz"]], "--bars": ["6", *NUMBERS],
                     "--bpm": ["120", *NUMBERS], "--sample-rate": ["100", *NUMBERS], "--seed": ["0", *NUMBERS],
                     "--meter": ["4/4", *meters], "--model": ["1", "9", "3/4-1", "x"], "--truth": OUTPUTS["csv"],
                     "--csv": OUTPUTS["csv"], "--param": ["warp=0.1", "wobble=1", "warp=x", "noise=-1"]}},
        "preprocess": {"pos": p["recording"], "opts": {"--out": ["out.npz", *OUTPUTS["npz"]], "--csv": OUTPUTS["csv"],
                       "--samples": ["200", *NUMBERS], "--bpm": NUMBERS, "--meter": meters, "--window": NUMBERS,
                       "--unit": ["mm", "parsec", ""], "--beats": p["beats"], "--max-gap": NUMBERS}},
        "plot": {"pos": p["gestures"] + p["recording"][:4], "opts": {"--out": ["fig.png", *OUTPUTS["png"]],
                 "--heatmap": OUTPUTS["png"], "--feature": ["speed", "jerk", "x"], "--gesture": p["gesture"]}},
        "learn": {"pos": p["gestures"] + p["recording"][:3], "opts": {"--out": ["out.json", *OUTPUTS["json"]],
                  "--csv": OUTPUTS["csv"], "--report": OUTPUTS["dir"], "--seed": ["0", *NUMBERS],
                  "--states": NUMBERS, "--components": NUMBERS, "--dtw-window": NUMBERS}},
        "benchmark": {"pos": None, "opts": {"--from-json": p["json"], "--markdown": OUTPUTS["md"],
                      "--json": OUTPUTS["json"], "--seeds": ["1000000000", "0", "-1", "abc"],
                      "--models": ["1", "x", "", "99"], "--report": OUTPUTS["dir"]}, "must_fail": True,
                      "one_bad_of": ["--seeds"]},
        "beats": {"pos": p["audio"], "opts": {"--reference": p["beats"], "--meter": meters, "--limit": ["16", "-1", "0"],
                  "--out": OUTPUTS["beats"], "--first-downbeat": NUMBERS, "--min-bpm": NUMBERS, "--max-bpm": NUMBERS}},
        "conduct": {"pos": p["audio"], "opts": {"--gesture": p["gesture"], "--out": ["outdir", *OUTPUTS["dir"]],
                    "--no-video": [None], "--beats": p["beats"], "--meter": meters, "--rate": ["100", *NUMBERS],
                    "--fps": NUMBERS, "--timing": ["smooth", "cubic"], "--goal-points": ["extrema", "peaks"],
                    "--first-downbeat": NUMBERS}, "always": ["--no-video"]},
        "info": {"pos": p["recording"] + p["gesture"] + p["audio"], "opts": {"--unit": ["mm", "parsec"]}},
        "serve": {"pos": p["player"] + p["recording"][-9:], "opts": {"--port": ["-1", "70000", "abc", "1"]},
                  "must_fail": True},
        "demo": {"pos": None, "opts": {"--out": OUTPUTS["dir"], "--bars": ["0", "-1", "abc", "2"],
                 "--music-seconds": ["0.9", "nan", "1e9", "-1"], "--seed": ["-1", "abc"]}, "must_fail": True,
                 "one_bad_of": ["--bars", "--music-seconds", "--seed"]},
        "live": {"pos": p["audio"], "opts": {"--gesture": p["gesture"], "--out": OUTPUTS["dir"], "--rate": NUMBERS,
                 "--meter": meters, "--reference": p["beats"], "--block": NUMBERS, "--seconds": ["2", *NUMBERS],
                 "--method": ["score", "pll", "pointer", "x"], "--osc": ["127.0.0.1:9", "nohost", "1.2.3.4:99999"]},
                 "always": ["--replay", "--no-osc", "--mute", "--seconds", "1"]},
        "robot": {"pos": p["performance"] + p["recording"][-9:], "opts": {"--robot": ["panda", "nope", ""],
                  "--out": ["outdir", *OUTPUTS["dir"]], "--rate": ["200", *NUMBERS], "--scale": NUMBERS,
                  "--centre": ["0.6,0,0.4", "x", "1,2", "nan,0,0"], "--plane": ["frontal", "diagonal"],
                  "--kp": NUMBERS, "--fps": NUMBERS}, "always": ["--no-video"]},
        "batch": {"pos": p["plan"] + p["recording"][-9:], "opts": {"--out": ["outdir", *OUTPUTS["dir"]],
                  "--workers": ["0", "-1", "abc", "100000"], "--max-failures": ["0", "1000", "abc"],
                  "--scheduler": ["tcp://127.0.0.1:1", "nonsense"], "--connect-timeout": ["0.1", "-1"]},
                  "must_fail": True},
    }  # fmt: skip


REQUIRED = {
    "simulate": ["--out"], "preprocess": ["--out"], "plot": ["--out"], "learn": ["--out"], "conduct": ["--gesture",
    "--out", "--beats"], "live": ["--gesture"], "robot": ["--robot", "--out"], "batch": ["--out"],
}  # fmt: skip


def generate_cli(pool: dict[str, list[Path]], n: int, seed: int) -> list[list[str]]:
    """``n`` command lines: mostly one or more bad values, some all-good (to check outputs on success)."""
    rng = random.Random(seed)
    commands = _commands(pool)
    names = sorted(commands)
    cases = []
    for i in range(n):
        name = names[i % len(names)]
        spec = commands[name]
        all_good = not spec.get("must_fail") and rng.random() < 0.05
        required = REQUIRED.get(name, [])
        argv = [name]
        if spec["pos"]:
            good = all_good or (not spec.get("must_fail") and rng.random() < 0.5)
            argv.append(
                spec["pos"][0] if good else rng.choice(spec["pos"][1:])
            )  # must_fail: a bad one always
        for opt, values in spec["opts"].items():
            if opt in required:
                value = values[0] if all_good or rng.random() < 0.75 else rng.choice(values)
            elif all_good or rng.random() > 0.3:
                continue
            else:
                value = rng.choice(values)
            argv += [opt] if value is None else [opt, value]
        # a command without a positional input (demo, benchmark) must fail too: with every option left out it
        # would run its full-length job (a minute or more of valid work, not a bad-input case)
        bad_only = spec.get("one_bad_of", [])
        if bad_only and not any(opt in argv for opt in bad_only):
            opt = rng.choice(bad_only)
            argv += [opt, rng.choice(spec["opts"][opt])]
        argv += spec.get("always", [])
        cases.append(argv)
    return cases


# -- running and judging ---------------------------------------------------------------------------------------
def _listing(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


def _hashes(paths: list[Path]) -> dict[str, str]:
    out = {}
    for p in paths:
        if p.is_file():
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
        elif p.is_dir():
            out[str(p)] = ",".join(sorted(_listing(p)))
    return out


def judge_cli_case(argv: list[str], case: Path) -> dict[str, Any] | None:
    """Run one command line in the fresh folder ``case`` (in this process); a finding, or ``None`` if it behaved.

    stdout and stderr are the process's own file descriptors 1 and 2 (redirected by :func:`_child`), so what C
    libraries print there is judged too.
    """
    from ictus.cli.main import main

    (case / "existing_dir").mkdir()
    (case / "afile").write_text("a file, not a folder\n")
    before = _listing(case)
    os.chdir(case)
    try:
        code = main(list(argv))
    except SystemExit as exc:  # main never exits itself; a command that does is a finding
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException as exc:
        return {"kind": "traceback", "argv": argv, "error": f"{type(exc).__name__}: {exc}"[:300]}
    finally:
        os.chdir(case.parent)
        sys.stdout.flush()
        sys.stderr.flush()
    after = _listing(case)
    stderr = Path(os.readlink("/proc/self/fd/2")).read_text(errors="replace")  # the file _child opened
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    if "Traceback" in stderr:
        return {"kind": "traceback", "argv": argv, "error": stderr[-300:]}
    if code not in OK_CODES:
        return {"kind": "exit_code", "argv": argv, "code": code, "error": stderr[-200:]}
    if code == 2:
        errors = [ln for ln in lines if not ln.startswith("warning:")]
        if len(errors) != 1 or not errors[0].startswith("error:"):
            return {"kind": "traceback", "argv": argv, "error": stderr[-300:]}
    new = after - before
    if code != 0 and new:
        return {"kind": "partial_output", "argv": argv, "code": code, "left": sorted(new)[:5]}
    stray = [n for n in new if Path(n).name.startswith(".") and Path(n).name != ".ictus-manifest.json"]
    if stray:
        return {"kind": "partial_output", "argv": argv, "code": code, "left": sorted(stray)[:5]}
    return None


def judge_api_case(label: str, call) -> dict[str, Any] | None:
    """Call ``call()``; a finding when it raises anything but an :class:`ictus.errors.IctusError`."""
    from ictus.errors import IctusError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the sweep judges errors; warnings are checked in the test suite
            call()
    except IctusError:
        return None
    except BaseException as exc:
        return {"kind": "escape", "call": label, "error": f"{type(exc).__name__}: {exc}"[:200]}
    return None


def _child(job: Callable[[], dict[str, Any] | None], result: Path, out: Path) -> None:
    """In a forked child: own process group, fds 1 and 2 into ``out``/``out.err``, the finding into ``result``."""
    code = 0
    try:
        os.setpgid(0, 0)  # the parent kills the whole group (a command's own subprocesses too) on a hang
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        for fd, path in ((1, out), (2, Path(f"{out}.err"))):
            target = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(target, fd)
            os.close(target)
        sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False), write_through=True)
        sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False), write_through=True)
        found = job()
        result.write_text(json.dumps({"finding": found}, default=str))
    except BaseException as exc:  # the judge itself failed: reported, never silent
        with contextlib.suppress(BaseException):
            result.write_text(json.dumps({"finding": {"kind": "sweep_error", "error": repr(exc)[:300]}}))
        code = 1
    finally:
        os._exit(code)


@dataclass
class _Running:
    index: int
    case: Path
    result: Path
    start: float = field(default_factory=time.perf_counter)
    killed: bool = False


def run_forked(
    jobs: list[Callable[[Path], dict[str, Any] | None]],
    work: Path,
    *,
    limit: float,
    parallel: int,
    on_tick: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every job in its own forked child (given a fresh folder), ``parallel`` at a time, killed after ``limit`` s.

    Returns one record per job: ``finding`` (or None), ``status`` (``done``, ``killed`` or ``died``), and its wall
    and CPU seconds (the child's own user + system time, from :func:`os.wait4`).
    """
    records: list[dict[str, Any]] = [{} for _ in jobs]
    pending = list(range(len(jobs)))[::-1]
    running: dict[int, _Running] = {}
    (work / "runs").mkdir(parents=True, exist_ok=True)
    while pending or running:
        while pending and len(running) < parallel:
            i = pending.pop()
            run = _Running(
                i, Path(tempfile.mkdtemp(dir=work, prefix=f"case{i}-")), work / "runs" / f"{i}.json"
            )
            run.result.unlink(missing_ok=True)
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                _child(lambda run=run: jobs[run.index](run.case), run.result, work / "runs" / f"{i}.out")
            running[pid] = run
        pid, status, usage = os.wait4(-1, os.WNOHANG)
        if pid == 0:
            now = time.perf_counter()
            for child, run in running.items():
                if now - run.start > limit and not run.killed:
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(child, signal.SIGKILL)
                    run.killed = True
            if on_tick is not None:
                on_tick()
            time.sleep(0.02)
            continue
        run = running.pop(pid, None)
        if run is None:
            continue
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(pid, signal.SIGKILL)  # what the command left running (a server, a worker) ends with it
        rec: dict[str, Any] = {
            "wall": round(time.perf_counter() - run.start, 2), "cpu": round(usage.ru_utime + usage.ru_stime, 2)
        }  # fmt: skip
        if run.killed:
            rec |= {"status": "killed", "finding": None}
        elif os.WIFSIGNALED(status) or not run.result.exists():
            rec |= {
                "status": "died",
                "finding": {"kind": "crash", "status": os.waitstatus_to_exitcode(status)},
            }
        else:
            rec |= {"status": "done", "finding": json.loads(run.result.read_text())["finding"]}
        records[run.index] = rec
        shutil.rmtree(run.case, ignore_errors=True)
    return records


def _api_cases(pool: dict[str, list[Path]], n: int, seed: int) -> list[tuple[str, Any]]:
    """``n`` Python calls with bad arguments (named by a label, run by a closure)."""
    import numpy as np

    rng = random.Random(seed)
    weird: list[Any] = [None, "x", -1, 0, 1e9, 10**12, float("nan"), float("inf"), True, [], {}, 1e-6, 2**62,
                        np.array([1.0, 2.0]), complex(1, 1), b"bytes", "3/4", 7]  # fmt: skip
    files = [p for paths in pool.values() for p in paths]

    def simulate_case():
        from ictus.simulate import simulate

        key = rng.choice(["n_bars", "tempo_bpm", "sample_rate", "lag", "subject", "meter", "model", "random_state",
                          "warp", "noise", "lab_up", "first_downbeat"])  # fmt: skip
        kwargs = {"n_bars": 6, key: rng.choice(weird)}
        return f"simulate({key}={kwargs[key]!r})", lambda: simulate(**kwargs)

    def read_case():
        from ictus.io.readers import read_recording

        path, key = rng.choice(files), rng.choice(["bpm", "meter", "first_beat", "unit", "hand", None])
        kwargs = {} if key is None else {key: rng.choice(weird)}
        return f"read_recording({Path(path).name}, {kwargs!r})", lambda: read_recording(path, **kwargs)

    def conduct_case():
        from ictus.conduct import conduct

        audio, gesture = rng.choice(files), rng.choice(pool["gesture"][:2] + files[:3])
        key = rng.choice(
            ["rate", "meter", "first_downbeat", "timing", "loudness", "goal_points", "beats", None]
        )
        kwargs = {} if key is None else {key: rng.choice(weird + pool["beats"][:2])}
        kwargs.setdefault("beats", pool["beats"][0])
        return f"conduct({Path(audio).name}, {Path(gesture).name}, {kwargs!r})", lambda: conduct(
            audio, gesture, **kwargs
        )

    def fit_case():
        from ictus.learn.generaliser import KeypointGeneraliser

        key = rng.choice(
            ["max_components", "n_states", "dtw_window", "velocity_source", "random_state", "retime"]
        )
        kwargs = {key: rng.choice(weird)}
        data = rng.choice([pool["gestures"][0], "x", None, np.zeros((3, 5, 4)), np.full((4, 20, 4), np.nan)])

        def run():
            from ictus.io.npz import load_any

            x = load_any(data) if isinstance(data, Path) else data
            return KeypointGeneraliser(**kwargs).fit(x)

        return f"KeypointGeneraliser({kwargs!r}).fit({type(data).__name__})", run

    def beats_case():
        from ictus.music.beats import track_beats

        key = rng.choice(["meter", "min_bpm", "max_bpm", "first_downbeat", "sr", "y"])
        kwargs = {
            "y": np.sin(np.arange(22050 * 3) * 0.05).astype(np.float32),
            "sr": 22050,
            key: rng.choice(weird),
        }
        return f"track_beats({key}={kwargs[key]!r})", lambda: track_beats(**kwargs)

    def load_case():
        from ictus.io.npz import load_any
        from ictus.learn.gesture import GeneralisedGesture
        from ictus.music.audio import load_audio
        from ictus.music.beatfile import read_beats

        path = rng.choice(files + weird[:3])
        fn = rng.choice([load_any, GeneralisedGesture.load, load_audio, read_beats])
        return f"{fn.__qualname__}({path!r:.40})", lambda: fn(path)

    def evaluate_case():
        from ictus.music.evaluate import evaluate_beats

        a, b = rng.choice([*weird, np.arange(10.0)]), rng.choice([*weird, np.arange(10.0)])
        return f"evaluate_beats({a!r:.30}, {b!r:.30})", lambda: evaluate_beats(a, b)

    makers = [simulate_case, read_case, conduct_case, fit_case, beats_case, load_case, evaluate_case]
    return [makers[i % len(makers)]() for i in range(n)]


def run_with_rerun(
    cases: list[Callable[[Path], dict[str, Any] | None]],
    labels: list[str],
    work: Path,
    *,
    timeout: float,
    rerun_timeout: float,
    parallel: int,
    on_tick: Callable[[], None] | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Run the cases; one killed at ``timeout`` runs again alone with ``rerun_timeout`` before it is called a hang.

    Returns the records (a hang's finding says how much CPU it used in the first limit: ~0 for a blocked read,
    about the wall time for a busy loop) and the *long runs*: cases that finished on the re-run, with their times.
    """
    records = run_forked(cases, work, limit=timeout, parallel=parallel, on_tick=on_tick)
    slow = [i for i, r in enumerate(records) if r["status"] == "killed"]
    long_runs = []
    if slow:
        again = run_forked([cases[i] for i in slow], work, limit=rerun_timeout, parallel=1, on_tick=on_tick)
        for i, rec in zip(slow, again, strict=True):
            first = records[i]
            records[i] = rec
            if rec["status"] == "killed":
                rec["finding"] = {"kind": "hang", "case": labels[i], "limit": rerun_timeout,
                                  "cpu_in_first_limit": first["cpu"]}  # fmt: skip
            else:
                long_runs.append({"case": labels[i], "wall": rec["wall"], "cpu": rec["cpu"]})
    return records, long_runs


class _Load:
    """Samples of the 1-minute load average while the sweep runs (the machine is shared)."""

    def __init__(self) -> None:
        self.samples: list[float] = []
        self.last = 0.0

    def tick(self) -> None:
        if time.perf_counter() - self.last >= 10.0:
            self.last = time.perf_counter()
            self.samples.append(os.getloadavg()[0])

    def summary(self) -> dict[str, float]:
        s = self.samples or [os.getloadavg()[0]]
        return {"min": round(min(s), 2), "mean": round(sum(s) / len(s), 2), "max": round(max(s), 2)}


def sweep(
    n_cli: int,
    n_api: int,
    *,
    seed: int = 0,
    timeout: float = 60.0,
    rerun_timeout: float = 600.0,
    jobs: int = 1,
    root: Path | None = None,
) -> dict:
    """Run the sweep; return the counts and the findings.

    Every case runs in its own forked child (:func:`run_forked`). A case still running after ``timeout`` s is
    killed and run again, alone, with ``rerun_timeout``: one that then finishes is a *long run* (judged like any
    other, and listed with its time); one that does not is a *hang*.
    """
    work = Path(tempfile.mkdtemp(prefix="ictus-sweep-")) if root is None else root
    t0, c0 = time.perf_counter(), time.process_time()
    load = _Load()
    pool = build_inputs(work / "inputs")
    inputs = [p for paths in pool.values() for p in paths if "fifo" not in p.name]
    before = _hashes(inputs)
    cli = generate_cli(pool, n_cli, seed)
    api = _api_cases(pool, n_api, seed + 1)
    cases: list[Callable[[Path], dict[str, Any] | None]] = [
        (lambda case, argv=argv: judge_cli_case(argv, case)) for argv in cli
    ] + [(lambda case, label=label, call=call: judge_api_case(label, call)) for label, call in api]
    labels = [" ".join(argv) for argv in cli] + [label for label, _ in api]
    records, long_runs = run_with_rerun(
        cases, labels, work, timeout=timeout, rerun_timeout=rerun_timeout, parallel=jobs, on_tick=load.tick
    )
    slowest = sorted(range(len(records)), key=lambda i: -records[i]["wall"])[:10]
    findings = [r["finding"] for r in records if r.get("finding")]
    changed = sorted(k for k, v in _hashes(inputs).items() if before.get(k) != v)
    kinds = Counter(f["kind"] for f in findings)
    per_command = Counter(argv[0] for argv in cli)
    walls = [r["wall"] for r in records]
    cpus = [r["cpu"] for r in records]
    shutil.rmtree(work, ignore_errors=True)
    return {
        "cli_cases": len(cli),
        "api_cases": len(api),
        "per_command": dict(sorted(per_command.items())),
        "tracebacks": kinds["traceback"],
        "partial_outputs": kinds["partial_output"],
        "hangs": kinds["hang"],
        "escapes": kinds["escape"],
        "unexpected_exit_codes": kinds["exit_code"],
        "crashes": kinds["crash"],
        "sweep_errors": kinds["sweep_error"],
        "inputs_changed": changed,
        "timeout_s": timeout,
        "rerun_timeout_s": rerun_timeout,
        "long_runs": long_runs,
        "case_seconds": {
            "wall_max": max(walls, default=0.0),
            "wall_total": round(sum(walls), 1),
            "cpu_max": max(cpus, default=0.0),
            "cpu_total": round(sum(cpus), 1),
        },
        "slowest_cases": [
            {"case": labels[i], "wall": records[i]["wall"], "cpu": records[i]["cpu"]} for i in slowest
        ],
        "seconds": round(time.perf_counter() - t0, 1),
        "parent_cpu_seconds": round(time.process_time() - c0, 1),
        "parallel": jobs,
        "load_average_1min": load.summary(),
        "seed": seed,
        "findings": findings[:100],
    }


BAD = (
    "tracebacks",
    "partial_outputs",
    "hangs",
    "escapes",
    "unexpected_exit_codes",
    "crashes",
    "sweep_errors",
)


def _commit() -> str | None:
    """The git commit of the code swept (None outside a git checkout)."""
    import subprocess

    try:
        done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10,
                              cwd=Path(__file__).resolve().parent)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000, help="generated command lines")
    parser.add_argument("--api", type=int, default=600, help="generated Python API calls")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--timeout", type=float, default=60.0, help="seconds before a case is killed and re-run"
    )
    parser.add_argument(
        "--rerun-timeout", type=float, default=600.0, help="seconds before a re-run is a hang"
    )
    parser.add_argument("--jobs", type=int, default=2, help="cases run side by side")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    result = sweep(
        args.cases, args.api, seed=args.seed, timeout=args.timeout, rerun_timeout=args.rerun_timeout,
        jobs=args.jobs,
    )  # fmt: skip
    import platform

    result["machine"] = {
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "nice": os.nice(0),
        "commit": _commit(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1, default=str) + "\n")
    summary = {
        k: v for k, v in result.items() if k not in ("findings", "per_command", "long_runs", "slowest_cases")
    }
    print(json.dumps(summary, indent=1, default=str))
    return 1 if sum(result[k] for k in BAD) or result["inputs_changed"] else 0


if __name__ == "__main__":
    sys.exit(main())
