"""Live conducting held at real-time pace for a long piece: ``ictus live SONG --mute`` (the CLI, paced by the
clock) on a 10-minute synthesised piece at 44.1 kHz, streaming OSC to a local listener, its memory sampled.

It runs as a child process so that its resident memory is its own: the piece is synthesised and written by a
first child, the learned gesture saved, then ``ictus live`` runs while this process samples its resident set
(``VmRSS``) every few seconds and counts the hand messages that arrive. The child's ``--report`` gives the
per-block cost, latency, pace and online beat scores against the exact beats.

``python -m benchmarks.bench_live_10min [--minutes 10]`` (takes the piece's length: run it with ``nice``)
writes ``benchmarks/results/bench_live_10min.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
HERE = Path(__file__).resolve().parent
SAMPLE_EVERY_S = 5.0


def _make(folder: Path, minutes: float) -> None:
    """Child step: the piece (WAV + beats) and the learned gesture (JSON) into ``folder``."""
    import soundfile as sf

    sys.path.insert(0, str(HERE))
    from bench_video import learned_gesture
    from ictus.music.beatfile import write_beats
    from ictus.music.synth import synthesise_demo

    music = synthesise_demo(duration=60.0 * minutes, sr=44100, random_state=0)
    sf.write(folder / "piece.wav", music.y, music.sr, subtype="PCM_16")
    write_beats(folder / "piece.beats", music.beats)
    learned_gesture().save(folder / "gesture.json")


def _rss_kib(pid: int) -> tuple[int, int]:
    """(VmRSS, VmHWM) of ``pid`` in KiB (0, 0 once it has gone)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0, 0
    val = {line.split(":")[0]: int(line.split()[1]) for line in text.splitlines() if line.startswith("Vm")}
    return val.get("VmRSS", 0), val.get("VmHWM", 0)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--make", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.make is not None:
        _make(args.make, args.minutes)
        return {}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        subprocess.run(
            [sys.executable, __file__, "--make", str(folder), "--minutes", str(args.minutes)], check=True
        )
        listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        listener.bind(("127.0.0.1", 0))
        listener.settimeout(0.5)
        port = listener.getsockname()[1]
        counts = {"hand": 0, "other": 0}
        hand_times: list[float] = []
        stop = threading.Event()

        def listen() -> None:
            while not stop.is_set():
                try:
                    data = listener.recv(256)
                except TimeoutError:
                    continue
                now = time.perf_counter()
                if data.startswith(b"/ictus/hand"):
                    counts["hand"] += 1
                    hand_times.append(now)
                else:
                    counts["other"] += 1

        th = threading.Thread(target=listen, daemon=True)
        th.start()
        ictus = Path(sys.executable).with_name("ictus")
        report = folder / "report.json"
        cmd = [str(ictus), "live", str(folder / "piece.wav"), "-g", str(folder / "gesture.json"), "--mute",
               "--osc", f"127.0.0.1:{port}", "--reference", str(folder / "piece.beats"), "--report", str(report)]  # fmt: skip
        t0 = time.perf_counter()
        child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        samples = []
        while child.poll() is None:
            rss, hwm = _rss_kib(child.pid)
            if rss:
                samples.append((round(time.perf_counter() - t0, 1), rss, hwm))
            time.sleep(SAMPLE_EVERY_S)
        wall = time.perf_counter() - t0
        out = child.stdout.read()
        stop.set()
        th.join()
        listener.close()
        if child.returncode != 0:
            raise SystemExit(f"ictus live failed ({child.returncode}):\n{out}")
        rep = json.loads(report.read_text())
    # while the piece plays: after start-up (imports, gesture, file: 30 s) and before the end-of-input work
    # (finishing the bar, scoring against the reference), which starts after the session's own wall time
    steady = [s for s in samples if 30.0 <= s[0] <= rep["wall_s"]] or samples[:1]
    # the rate while the music plays (the final rest is sent at once after the end of input)
    paced = [t for t in hand_times if t < hand_times[0] + rep["audio_s"] - 1.0] if hand_times else []
    span = paced[-1] - paced[0] if len(paced) > 1 else float("nan")
    res = {
        "benchmark": "bench_live_10min",
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, load average "
        f"{load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end (shared with other jobs); run with nice",
        "command": "ictus live piece.wav -g gesture.json --mute --osc 127.0.0.1:PORT --reference piece.beats --report r.json",
        "minutes": args.minutes,
        "wall_s": wall,
        "audio_s": rep["audio_s"],
        "pace": rep["audio_s"] / rep["wall_s"],
        "peak_rss_mib": max(s[2] for s in samples) / 1024 if samples else None,
        "rss_mib_after_30s": steady[0][1] / 1024 if steady else None,
        "rss_mib_last_while_playing": steady[-1][1] / 1024 if steady else None,
        "rss_growth_mib_while_playing": (steady[-1][1] - steady[0][1]) / 1024 if steady else None,
        "rss_mib_at_exit": samples[-1][1] / 1024 if samples else None,
        "rss_samples": samples,
        "hand_messages_received": counts["hand"],
        "hand_rate_hz_received": (len(paced) - 1) / span if span == span and span > 0 else None,
        "report": rep,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_live_10min.json").write_text(json.dumps(res, indent=1) + "\n")
    (RESULTS / "bench_live_10min.md").write_text(_markdown(res))
    print(_markdown(res))
    return res


def _f(v, fmt: str = "{:.3f}") -> str:
    return "–" if v is None else fmt.format(v)


def _markdown(r: dict) -> str:
    rep = r["report"]
    return (
        f"# bench_live_10min\n\nMachine: {r['machine']}\n\n`{r['command']}` on a {r['minutes']:g}-minute synthesised "
        f"piece at 44.1 kHz, blocks of 512, 100 Hz hand rate.\n\n"
        f"- pace: {rep['audio_s']:.1f} s of audio in {rep['wall_s']:.1f} s wall ({r['pace']:.4f}× real time)\n"
        f"- resident memory of the `ictus live` process (sampled every {SAMPLE_EVERY_S:g} s): while the piece plays "
        f"{r['rss_mib_after_30s']:.1f} MiB after 30 s, {r['rss_mib_last_while_playing']:.1f} MiB at the last sample "
        f"({r['rss_growth_mib_while_playing']:+.2f} MiB over the piece); peak {r['peak_rss_mib']:.1f} MiB (VmHWM), "
        f"{r['rss_mib_at_exit']:.1f} MiB at the last sample before exit (scoring against the reference)\n"
        f"- per-block compute: wall median {rep['block_ms_median']:.3f} ms, p99 {rep['block_ms_p99']:.3f} ms, max "
        f"{rep['block_ms_max']:.1f} ms; the conducting thread's CPU time median {_f(rep.get('block_cpu_ms_median'))} ms, "
        f"p99 {_f(rep.get('block_cpu_ms_p99'))} ms; latency block arrival → first OSC hand message: median "
        f"{rep['latency_ms_median']:.3f} ms, p99 {rep['latency_ms_p99']:.3f} ms (scheduling: "
        f"{rep.get('scheduling', 'normal')})\n"
        f"- {r['hand_messages_received']} hand messages received at {r['hand_rate_hz_received']:.2f} Hz\n"
        f"- online beats against the exact ones (phase tracker `{rep.get('method', 'score')}`): F {rep['f_measure']:.3f}, CMLt {rep['cmlt']:.3f}, lock "
        f"{rep['lock_beats']} beats, goal |error| median {rep['goal_error_ms_median']:.1f} ms\n"
    )


if __name__ == "__main__":
    main()
