"""Live conducting, measured: online beat accuracy, lock, goal-point timing, compute cost, latency, jerk, memory.

Every case runs the causal chain of ``ictus live --replay`` (blocks of 512 samples through
:class:`ictus.conduct.live.LiveConductor`), for both phase trackers (``score`` and ``pll``), on
- the annotated real clips of ``../shared/data`` (GTZAN ``country.00000``; the 2.8 s madmom sample),
- synthesised music with exact beats (``ictus.music.synth``), split into a *tune* part (the cases the constants
  were chosen on) and a *check* part (other seeds, tempi, meters and sudden changes, never tuned on);
- the check part of issue 11's beat development set (``benchmarks/devset.py``: every version, score tracker only;
  its tune part is what the live constants were tuned on, with the tune cases above);
then the cost: a 10-minute piece at 44.1 kHz replayed (×real time, per-block time against the 11.6 ms block
period, traced peak memory), and 30 s at real-time pace with OSC to a local listener (latency, tick rate).

``python -m benchmarks.bench_live`` writes ``benchmarks/results/bench_live.json`` and ``bench_live.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
sys.path.insert(0, str(Path(__file__).resolve().parent))


def _gesture():
    from bench_video import learned_gesture

    return learned_gesture()


def _subito(a: float, b: float, *, seed: int = 0, meter: int = 4, duration: float = 40.0):
    from ictus.music.synth import synthesise_demo

    return synthesise_demo(duration=duration, sr=22050, meter=meter, tempo=((0, a), (0.5, a), (0.5001, b), (1, b)),
                           tempo_span=duration, random_state=seed)  # fmt: skip


def _steady(bpm: float, *, seed: int = 0, meter: int = 4, duration: float = 30.0):
    from ictus.music.synth import synthesise_demo

    return synthesise_demo(
        duration=duration, sr=22050, meter=meter, tempo=((0, bpm), (1, bpm)), random_state=seed
    )


def cases() -> list[dict]:
    """(name, part, audio, sr, reference beats, meter)."""
    from ictus.io.shared import shared_data_dir
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats
    from ictus.music.synth import synthesise_demo, synthesise_glide

    out = []
    data = shared_data_dir()
    a = load_audio(data / "beats_gtzan_country" / "country.00000.wav")
    ref = read_beats(next((data / "beats_gtzan_country").glob("*.beats"))).times
    out.append(
        {
            "name": "GTZAN country.00000 (real, 30 s)",
            "part": "real",
            "y": a.y,
            "sr": a.sr,
            "ref": ref,
            "meter": 4,
        }
    )
    m = load_audio(data / "beats_madmom_sample" / "sample.wav")
    out.append({"name": "madmom sample (real, 2.8 s)", "part": "real", "y": m.y, "sr": m.sr,
                "ref": read_beats(data / "beats_madmom_sample" / "sample.beats").times, "meter": 4})  # fmt: skip
    synth = [
        ("tune", "demo 40 s 96→124→84 BPM", synthesise_demo(duration=40, sr=22050, random_state=0), 4),
        ("tune", "glide 90↔140 BPM 60 s", synthesise_glide(duration=60, sr=22050), 4),
        ("tune", "subito 80→120", _subito(80, 120), 4),
        ("tune", "subito 120→75", _subito(120, 75), 4),
        ("check", "demo 60 s, seed 3", synthesise_demo(duration=60, sr=22050, random_state=3), 4),
        (
            "check",
            "demo 40 s 3/4, seed 1",
            synthesise_demo(duration=40, sr=22050, meter=3, random_state=1),
            3,
        ),
        ("check", "steady 70 BPM", _steady(70, seed=2), 4),
        ("check", "steady 140 BPM", _steady(140, seed=4), 4),
        ("check", "subito 100→70", _subito(100, 70, seed=5), 4),
        ("check", "subito 60→100", _subito(60, 100, seed=6), 4),
        ("check", "subito 130→90", _subito(130, 90, seed=7), 4),
    ]
    for part, name, music, meter in synth:
        out.append(
            {
                "name": name,
                "part": part,
                "y": music.y,
                "sr": music.sr,
                "ref": music.beats.times,
                "meter": meter,
            }
        )
    return out


_GESTURES: dict[str, object] = {}


def _gesture_for(meter: int | str, g4):
    """The learned 4/4 model-1 gesture, or the simulator's pattern for ``meter`` (3, 2, "3/4", "2/4", "6/8")
    learned the same way (cached)."""
    key = meter if isinstance(meter, str) else f"{meter}/4"
    if key == "4/4":
        return g4
    if key not in _GESTURES:
        from ictus.learn.generaliser import KeypointGeneraliser
        from ictus.preprocess import preprocess
        from ictus.simulate import simulate

        rec = simulate(model=f"{key}-1", n_bars=20).recording
        _GESTURES[key] = KeypointGeneraliser(random_state=0).fit(preprocess(rec)).gesture_
    return _GESTURES[key]


def run_case(case: dict, gesture, method: str) -> dict:
    from ictus.conduct.live import LiveConductor
    from ictus.conduct.live_report import cost_scores, live_scores

    c = LiveConductor(_gesture_for(case["meter"], gesture), sr=case["sr"], rate=100.0, method=method)
    y = case["y"]
    t0 = time.perf_counter()
    for i in range(0, y.size, 512):
        c.process(y[i : i + 512])
    c.finish()
    wall = time.perf_counter() - t0
    r = live_scores(case["ref"], c.beat_times(), c.goal_times())
    r.update(cost_scores(c.stats.block_s, c.stats.latency_s, c.stats.jerk_peak, c.stats.block_cpu_s))
    r["x_real_time"] = y.size / case["sr"] / wall
    return r


def accuracy(methods=("score", "pll")) -> list[dict]:
    g = _gesture()
    rows = []
    for case in cases():
        for method in methods:
            r = run_case(case, g, method)
            rows.append({"case": case["name"], "part": case["part"], "method": method, **r})
            print(f"{method:5s} {case['name']:34s} F {r['f_measure']:.3f} CMLt {r['cmlt']:.3f} lock {r['lock_beats']} "
                  f"goal {r['goal_error_ms_median']} ms, jerk {r['jerk_peak']:.0f}", flush=True)  # fmt: skip
    return rows


def devset_rows(part: str = "check", method: str = "score") -> list[dict]:
    """Every version of the beat development set's ``part`` (``benchmarks/devset.py``, issue 11's set), through
    the same causal chain; the meter of a concatenation is its first section's (the live conductor keeps one)."""
    import devset

    g = _gesture()
    rows = []
    for piece in devset.pieces(parts=(part,)):
        meter = piece.sections[0][1]
        case = {"y": piece.y, "sr": piece.sr, "ref": piece.times, "meter": meter}
        r = run_case(case, g, method)
        info = piece.info
        group = (
            "real" if piece.real else "concat" if piece.base.startswith("concat") else info.get("law", "?")
        )
        rows.append({"case": piece.name, "part": f"devset-{part}", "method": method, "group": group,
                     "meter": meter, "predict_bound_f": predict_bound(piece.times), **r})  # fmt: skip
        print(
            f"{piece.name:48s} F {r['f_measure']:.3f} CMLt {r['cmlt']:.3f} lock {r['lock_beats']}", flush=True
        )
    return rows


def predict_bound(ref: np.ndarray) -> float:
    """F of an oracle that knows every annotated beat so far and predicts the next one a beat ahead (the last
    beat plus the last interval): what declaring beats at their predicted time can reach on this piece."""
    from ictus.music.evaluate import evaluate_beats

    ref = np.asarray(ref, dtype=float)
    if ref.size < 4:
        return 0.0
    pred = np.unique(ref[1:-1] + np.diff(ref)[:-1])
    return float(evaluate_beats(ref, pred)["f_measure"])


def devset_summary(rows: list[dict]) -> list[dict]:
    """Per group (real clips, concatenations, each tempo law) and overall: means, passes, locks, octave errors."""
    out = []
    groups = sorted({r["group"] for r in rows})
    for g in [*groups, "all"]:
        sel = [r for r in rows if g in ("all", r["group"])]
        locks = [v for r in sel for v in [r["lock_start"], *r["lock_changes"]]]
        goal = [r["goal_error_ms_median"] for r in sel if r["goal_error_ms_median"] is not None]
        out.append({
            "group": g, "n": len(sel),
            "f_mean": float(np.mean([r["f_measure"] for r in sel])),
            "cmlt_mean": float(np.mean([r["cmlt"] for r in sel])),
            "share_f85_cmlt75": float(np.mean([r["f_measure"] >= 0.85 and r["cmlt"] >= 0.75 for r in sel])),
            "share_locks_within_4": float(np.mean([v is not None and v <= 4 for v in locks])) if locks else None,
            "locks_never": sum(v is None for v in locks), "n_locks": len(locks),
            "goal_ms_median_of_medians": float(np.median(goal)) if goal else None,
            "octave_errors": sum(bool(r["octave_error"]) for r in sel),
            "predict_bound_f_mean": float(np.mean([r["predict_bound_f"] for r in sel])),
        })  # fmt: skip
    return out


def cost(minutes: float = 10.0, method: str = "score") -> dict:
    """A long piece at 44.1 kHz replayed: speed, per-block time against the block period, traced peak memory."""
    from ictus.conduct.live import LiveConductor
    from ictus.music.synth import synthesise_demo

    g = _gesture()
    music = synthesise_demo(duration=60.0 * minutes, sr=44100, random_state=0)
    y, sr = music.y, music.sr
    c = LiveConductor(g, sr=sr, rate=100.0, method=method)
    cpu_ms = []
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(0, y.size, 512):
        k0 = time.process_time()
        c.process(y[i : i + 512])
        cpu_ms.append((time.process_time() - k0) * 1000)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    b = c.stats.block_s  # wall time per block (DurationLog)
    cb = np.asarray(cpu_ms)
    period_ms = 512 / sr * 1000
    # memory: a second run of the first 2 minutes under tracemalloc, peak sampled after each minute
    tracemalloc.start()
    c2 = LiveConductor(g, sr=sr, rate=100.0, method=method)
    peaks = []
    for i in range(0, min(y.size, 120 * sr), 512):
        c2.process(y[i : i + 512])
        if (i // 512) % round(30 * sr / 512) == 0 and i:  # every 30 s of audio
            peaks.append(tracemalloc.get_traced_memory()[1] / 2**20)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return {
        "piece_s": y.size / sr, "sample_rate": sr, "block": 512, "block_period_ms": period_ms,
        "x_real_time": y.size / sr / wall, "x_real_time_cpu": y.size / sr / cpu,
        "cpu_block_ms_median": float(np.median(cb)), "cpu_block_ms_p99": float(np.percentile(cb, 99)),
        "cpu_blocks_over_2ms": float(np.mean(cb > 2.0)), "block_ms_median": 1000 * b.percentile(50), "block_ms_p99": 1000 * b.percentile(99),
        "block_ms_max": 1000 * b.max, "blocks_over_2ms": b.fraction_above(2e-3),
        "blocks_over_period": b.fraction_above(period_ms / 1000), "peak_traced_mib_2min": peak, "peak_by_minute_mib": peaks,
        "tracker_state_entries": len(c.tracker.state.beats),
    }  # fmt: skip


def realtime(seconds: float = 30.0) -> dict:
    """Real-time pace with OSC to a local listener: latency from a block's arrival to its first hand message."""
    import soundfile as sf
    from pythonosc.dispatcher import Dispatcher
    from pythonosc.osc_server import ThreadingOSCUDPServer

    from ictus.conduct.live import LiveConductor
    from ictus.conduct.live_run import FileSource, LiveSession
    from ictus.conduct.osc import OscSink
    from ictus.music.synth import synthesise_demo

    got = []
    disp = Dispatcher()
    disp.map("/ictus/hand", lambda *a: got.append(time.perf_counter()))
    server = ThreadingOSCUDPServer(("127.0.0.1", 0), disp)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    music = synthesise_demo(duration=seconds, sr=44100, random_state=0)
    path = RESULTS / ".bench_live_rt.wav"
    sf.write(path, music.y, music.sr)
    try:
        c = LiveConductor(_gesture(), sr=music.sr, rate=100.0, method="score",
                          sinks=[OscSink("127.0.0.1", server.server_address[1])])  # fmt: skip
        s = LiveSession(c, FileSource(path), speed=1.0, realtime=True)  # as `ictus live` runs
        try:
            s.run()
        finally:
            s.stop()
    finally:
        os.unlink(path)
        server.shutdown()
        server.server_close()
    lat = c.stats.latency_s
    t = np.asarray(got)
    t = t[t < t[0] + seconds - 1.0] if t.size else t  # the real-time part (not the final rest, sent at once)
    rate = (t.size - 1) / (t[-1] - t[0]) if t.size > 1 else float("nan")
    return {"seconds": seconds, "wall_s": s.wall_s, "scheduling": s.scheduling, "latency_ms_median": 1000 * lat.percentile(50),
            "latency_ms_p99": 1000 * lat.percentile(99), "latency_ms_max": 1000 * lat.max,
            "hand_messages_received": len(got), "hand_rate_hz_received": float(rate)}  # fmt: skip


def _markdown(res: dict) -> str:
    lines = ["# bench_live", "", f"Machine: {res['machine']}", "",
             "| part | case | tracker | F | CMLt | AMLt | lock (beats) | goal error median / p95 [ms] | octave error | peak jerk [m/s³] |",
             "|---|---|---|---:|---:|---:|---:|---:|---|---:|"]  # fmt: skip

    def f(v, fmt="{:.3f}"):
        return "–" if v is None else fmt.format(v)

    for r in res["accuracy"]:
        lock = "never" if r["lock_beats"] is None else str(r["lock_beats"])
        lines.append(f"| {r['part']} | {r['case']} | {r['method']} | {f(r['f_measure'])} | {f(r['cmlt'])} | {f(r['amlt'])} | "
                     f"{lock} | {f(r['goal_error_ms_median'], '{:.1f}')} / {f(r['goal_error_ms_p95'], '{:.0f}')} | "
                     f"{'yes' if r['octave_error'] else 'no'} | {r['jerk_peak']:.0f} |")  # fmt: skip
    for key in ("devset", "devset_tune"):
        dev = res.get(key)
        if not dev:
            continue
        lines += ["", f"## Development set of the beats issue (benchmarks/devset.py), {dev['part']} part: every version "
                  f"({len(dev['rows'])}), score tracker", "",
                  "| group | n | mean F | mean CMLt | F ≥ .85 and CMLt ≥ .75 | locks within 4 beats | never locked | "
                  "goal error median (median over pieces) [ms] | octave errors | oracle F a beat ahead |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
        for g in dev["summary"]:
            share4 = "–" if g["share_locks_within_4"] is None else f"{100 * g['share_locks_within_4']:.0f} %"
            lines.append(f"| {g['group']} | {g['n']} | {g['f_mean']:.3f} | {g['cmlt_mean']:.3f} | "
                         f"{100 * g['share_f85_cmlt75']:.0f} % | {share4} | {g['locks_never']} of {g['n_locks']} | "
                         f"{f(g['goal_ms_median_of_medians'], '{:.1f}')} | {g['octave_errors']} | "
                         f"{f(g.get('predict_bound_f_mean'))} |")  # fmt: skip
        lines += ["", "| piece | meter | F | CMLt | lock (start; changes) | goal error median / p95 [ms] | octave error |",
                  "|---|---|---:|---:|---|---:|---|"]  # fmt: skip
        for r in dev["rows"]:
            lk = "never" if r["lock_start"] is None else str(r["lock_start"])
            ch = ", ".join("never" if v is None else str(v) for v in r["lock_changes"])
            lines.append(f"| {r['case']} | {r['meter']} | {r['f_measure']:.3f} | {r['cmlt']:.3f} | {lk}{'; ' + ch if ch else ''} | "
                         f"{f(r['goal_error_ms_median'], '{:.1f}')} / {f(r['goal_error_ms_p95'], '{:.0f}')} | "
                         f"{'yes' if r['octave_error'] else 'no'} |")  # fmt: skip
    c = res.get("cost")
    if c:
        lines += ["", f"Cost, {c['piece_s'] / 60:.0f}-minute piece at {c['sample_rate']} Hz in blocks of {c['block']}: "
                  f"{c['x_real_time']:.0f}× real time by the wall clock ({c['x_real_time_cpu']:.0f}× by this process's CPU "
                  f"time; CPU per block median {c['cpu_block_ms_median']:.2f} ms, p99 {c['cpu_block_ms_p99']:.2f} ms, "
                  f"{100 * c['cpu_blocks_over_2ms']:.2f} % over 2 ms); wall per block median {c['block_ms_median']:.2f} ms, p99 "
                  f"{c['block_ms_p99']:.2f} ms, max {c['block_ms_max']:.1f} ms ({100 * c['blocks_over_2ms']:.2f} % over 2 ms, "
                  f"{100 * c['blocks_over_period']:.3f} % over the {c['block_period_ms']:.1f} ms block period); traced peak "
                  f"{c['peak_traced_mib_2min']:.1f} MiB over 2 minutes (every 30 s: "
                  f"{', '.join(f'{p:.1f}' for p in c['peak_by_minute_mib'])} MiB)."]  # fmt: skip
    r = res.get("realtime")
    if r:
        lines += ["", f"Real-time pace, {r['seconds']:.0f} s with OSC to a local listener: latency median "
                  f"{r['latency_ms_median']:.2f} ms, p99 {r['latency_ms_p99']:.2f} ms, max {r['latency_ms_max']:.1f} ms "
                  f"(scheduling: {r.get('scheduling', 'normal')}); "
                  f"{r['hand_messages_received']} hand messages at {r['hand_rate_hz_received']:.1f} Hz received."]  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="accuracy only (no 10-minute piece, no real-time run)"
    )
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument(
        "--cost-only", action="store_true", help="re-measure cost and latency, keep the accuracy rows"
    )
    parser.add_argument("--no-devset", action="store_true", help="skip the development set's check part")
    parser.add_argument(
        "--keep-devset",
        action="store_true",
        help="re-measure the cases, cost and latency, keep the development set's rows of the previous run "
        "(when the tracker is unchanged: no extra look at its check part)",
    )
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    res: dict = {"benchmark": "bench_live", "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
                 f"{platform.python_version()}, load average {load:.1f} at the start (shared with other jobs)"}  # fmt: skip
    if args.cost_only:
        prev = json.loads((RESULTS / "bench_live.json").read_text())
        res["accuracy"] = prev["accuracy"]
        for key in ("devset", "devset_tune"):
            if key in prev:
                res[key] = prev[key]
    else:
        res["accuracy"] = accuracy()
        if args.keep_devset:
            prev = json.loads((RESULTS / "bench_live.json").read_text())
            for key in ("devset", "devset_tune"):
                if key in prev:
                    res[key] = {**prev[key], "from_previous_run": True}
        elif not args.no_devset:
            rows = devset_rows("check")
            res["devset"] = {"part": "check", "rows": rows, "summary": devset_summary(rows)}
            tune = devset_rows("tune")
            res["devset_tune"] = {"part": "tune", "rows": tune, "summary": devset_summary(tune)}
    if not args.quick:
        res["cost"] = cost(args.minutes)
        print("cost", res["cost"], flush=True)
        res["realtime"] = realtime()
        print("realtime", res["realtime"], flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_live.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
    (RESULTS / "bench_live.md").write_text(_markdown(res))
    return res


if __name__ == "__main__":
    main()
