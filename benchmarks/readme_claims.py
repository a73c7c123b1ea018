"""README's speed claims (and the bad-input sweep's counts), rendered from the results in ``benchmarks/results/``.

Every sentence or table row of the README that states how fast something is (or how much memory it takes) is
produced here from the JSON its benchmark wrote; ``tests/test_readme_numbers.py`` checks that each rendered text
is in the README, word for word (whitespace aside). After re-running a benchmark, print what the README must say:

    python -m benchmarks.readme_claims          # every claim, and whether the README holds it (exit 1 if not)

Numbers the README quotes from elsewhere (ANCHORS' figures, the measurements of earlier issues) are named as such
in the text and are not claims about this code.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


def _load(name: str) -> dict:
    return json.loads((RESULTS / name).read_text(encoding="utf-8"))


def _ms(seconds: float) -> str:
    """Milliseconds with two significant figures below 10 ms (7.7), whole milliseconds above (48)."""
    value = seconds * 1000
    return f"{value:.1f}" if value < 10 else f"{value:.0f}"


# -- learning (benchmarks/results/learn.json, python -m benchmarks.bench_learn) --------------------------------
def baum_welch() -> list[str]:
    d = _load("learn.json")["baum_welch"]
    ratio = d["hmmlearn_10_iter_s"] / d["numpy_10_iter_s"]
    return [
        f"is {ratio:.1f}× faster here (10 Baum–Welch iterations, 10 states: {d['numpy_10_iter_s']:.3f} s against "
        f"hmmlearn's {d['hmmlearn_10_iter_s']:.3f} s"
    ]


def dtw_pair() -> list[str]:
    d = _load("learn.json")["dtw_one_pair"]
    return [
        f"warps every cycle in one compiled pass ({d['ictus_dtw_path_euclidean_ms']:.2f} ms per 200×4 pair)"
    ]


def learn_stages() -> list[str]:
    d = _load("learn.json")
    fit, machine = d["fit_38_cycles"], d["machine"]
    start, end = machine["load_average_1min"], machine["load_average_1min_end"]
    load = f"{start:.0f}" if round(start) == round(end) else f"{min(start, end):.0f}–{max(start, end):.0f}"
    stages = " | ".join(_ms(fit[s]["cpu_median_s"]) for s in ("dpgmm", "hmm", "viterbi", "dtw", "spline"))
    total = fit["total"]
    fresh, archive = d["fresh_process"], d["archive_10000"]
    return [
        f"| median CPU time, ms (`python -m benchmarks.bench_learn`, load average {load}) | {stages} | "
        f"**{_ms(total['cpu_median_s'])}** |",
        f"(load average {start:.1f} at the start, {end:.1f} at the end). **38 cycles:** median of 5 fresh fits "
        f"{total['cpu_median_s'] * 1000:.1f} ms CPU ({total['median_s'] * 1000:.1f} ms wall under that load)",
        f"**A fresh process** (`ictus learn`): imports {fresh['import_s']:.2f} s wall, numba's import and the kernels' "
        f"cache load {fresh['kernels_s']:.2f} s wall ({fresh['kernels_cpu_s']:.2f} s CPU: the price of the",
        f"then the first fit {fresh['first_fit_s']:.2f} s wall ({fresh['first_fit_cpu_s']:.2f} s CPU).",
        f"**Archive scale:** {archive['n_cycles']:,} cycles ({archive['data_mb']:.0f} MB of data) in a fresh process "
        f"took {archive['fit_s']:.1f} s wall, {archive['fit_cpu_s']:.1f} s CPU, and peaked at "
        f"{archive['peak_rss_mb']:.0f} MB resident ({archive['rss_before_fit_mb']:.0f} MB before the fit",
    ]


# -- the comparison (benchmarks/results/benchmark_simulated.json, ictus benchmark) -----------------------------
def fit_times() -> list[str]:
    """GMR, DBA and the fast baselines against the key-point learners, from the table's mean fit times."""
    doc = _load("benchmark_simulated.json")
    per: dict[str, list[float]] = {}
    for r in doc["results"]:
        if r["metric"] == "fit_seconds":
            per.setdefault(r["method"], []).append(r["mean"])
    fit = {m: float(np.mean(v)) for m, v in per.items()}
    keypoint = [fit[m] for m in ("keypoint", "paper", "hsmm", "keypoint_retimed")]
    default = fit[doc["config"]["default_method"]]
    fast = [default / fit[m] for m in ("uniform_spline", "mean", "promp")]
    return [
        f"the key-point learners take {min(keypoint) / fit['gmr']:.1f}–{max(keypoint) / fit['gmr']:.1f}× as long "
        f"as GMR and {min(keypoint) / fit['dba']:.1f}–{max(keypoint) / fit['dba']:.1f}× as long as DBA, and the "
        f"uniform spline, the mean and the ProMP are {min(fast):.0f}–{max(fast):.0f}× faster than the default"
    ]


# -- beats, conducting, video (bench_beats.json, bench_conduct.json, bench_video.json) -------------------------
def beats_speed() -> list[str]:
    """The beat table and its speed line, as ``python -m benchmarks.bench_beats --readme`` renders them."""
    from benchmarks import bench_beats

    return [bench_beats.readme_table(_load("bench_beats.json"))]


def conduct_speed() -> list[str]:
    c, v = _load("bench_conduct.json"), _load("bench_video.json")
    return [
        f"| beat tracking + loudness + adaptation of a {c['piece_s'] / 60:.0f}-minute piece | "
        f"{c['tracking_plus_adaptation_s']:.2f} s ({c['x_real_time']:.0f}× real time), peak traced memory "
        f"{c['peak_traced_mib']:.0f} MiB |",
        f"| MP4 of a {v['piece_s'] / 60:.0f}-minute piece at {v['fps']:.0f} fps ({v['size_px'][0]}×{v['size_px'][1]}, "
        f"H.264 + AAC) | {v['wall_s']:.1f} s ({v['frames_per_s']:.0f} frames/s; target < {v['goal_s']:.0f} s) |",
    ]


# -- live (bench_live.json) ----------------------------------------------------------------------------------
def live_accuracy() -> list[str]:
    """The live accuracy rows of the default tracker (the beat pointer, ``bench_live_pointer.json``): GTZAN, the
    synthesised tune/check cases, both parts of the development set."""
    d = _load("bench_live_pointer.json")
    score = [r for r in d["accuracy"] if r["method"] == "pointer"]
    g = next(r for r in score if r["case"].startswith("GTZAN"))
    lock = "never" if g["lock_beats"] is None else f"after {g['lock_beats']} beats"
    rows = [
        f"| GTZAN `country.00000` (real, human annotation) | F {g['f_measure']:.3f}, CMLt {g['cmlt']:.3f}, AMLt "
        f"{g['amlt']:.3f}, lock {lock}, goal error median {g['goal_error_ms_median']:.1f} ms, "
        f"{'an' if g['octave_error'] else 'no'} octave error |"
    ]
    part = {k: [r for r in score if r["part"] == k] for k in ("tune", "check")}
    changes = [
        f"{r['case'].removeprefix('subito ')} {'never' if v is None else v}"
        for k in ("tune", "check")
        for r in part[k]
        if r["case"].startswith("subito")
        for v in r["lock_changes"]
    ]
    goal = [
        np.median([r["goal_error_ms_median"] for r in part[k] if r["goal_error_ms_median"] is not None])
        for k in part
    ]
    n_oct = sum(r["octave_error"] for k in part for r in part[k])
    rows.append(
        f"| synthesised music with exact beats, {len(part['tune'])} tune / {len(part['check'])} check cases (sudden "
        f"changes, glides, 3/4, 70–140 BPM) | mean F {np.mean([r['f_measure'] for r in part['tune']]):.3f} / "
        f"{np.mean([r['f_measure'] for r in part['check']]):.3f}, CMLt {np.mean([r['cmlt'] for r in part['tune']]):.3f} / "
        f"{np.mean([r['cmlt'] for r in part['check']]):.3f}; beats to lock after each sudden change: {', '.join(changes)}; "
        f"goal error median {goal[0]:.1f} / {goal[1]:.1f} ms; {n_oct or 'no'} octave error{'s' if n_oct != 1 else ''} |"
    )
    for key, what in (("devset", "check part (never tuned on)"), ("devset_tune", "tune part (tuned on)")):
        dev = d[key]
        if dev.get("from_previous_run"):  # held out: kept from the run before the tracker's last change
            what = what.replace(")", "; the tracker before its level check, not re-run)")
        a = next(x for x in dev["summary"] if x["group"] == "all")
        n_pass = round(a["share_f85_cmlt75"] * a["n"])
        rows.append(
            f"| issue 11's development set, {what}: {a['n']} versions | mean F {a['f_mean']:.3f}, CMLt "
            f"{a['cmlt_mean']:.3f}; {n_pass} of {a['n']} at F ≥ .85 and CMLt ≥ .75; {100 * a['share_locks_within_4']:.0f} % of "
            f"locks within 4 beats; {a['octave_errors']} octave errors; an oracle predicting each annotated beat a beat "
            f"ahead: F {a['predict_bound_f_mean']:.3f} |"
        )
    return rows


def live_speed() -> list[str]:
    c = _load("bench_live_pointer.json")["cost"]  # the default tracker's replay
    r = _load("bench_live.json")["realtime"]  # the score tracker's 30 s paced run
    ten = _load("bench_live_10min.json")
    rep = ten["report"]
    return [
        f"| a {c['piece_s'] / 60:.0f}-minute piece at {c['sample_rate'] / 1000:.1f} kHz, replayed | "
        f"{c['x_real_time_cpu']:.0f}× real time by CPU time, {c['x_real_time']:.0f}× by the wall clock; per block CPU "
        f"p99 {c['cpu_block_ms_p99']:.2f} ms, wall p99 {c['block_ms_p99']:.1f} ms; traced peak "
        f"{c['peak_traced_mib_2min']:.1f} MiB |",
        f"| {ten['minutes']:.0f} minutes at real-time pace (`ictus live --mute`, OSC to a local listener) | "
        f"{rep['audio_s']:.1f} s in {rep['wall_s']:.1f} s; resident memory {ten['rss_mib_after_30s']:.1f} → "
        f"{ten['rss_mib_last_while_playing']:.1f} MiB over the piece (peak {ten['peak_rss_mib']:.1f} MiB); "
        f"{ten['hand_rate_hz_received']:.2f} Hz of `/ictus/hand`; latency p99 {rep['latency_ms_p99']:.1f} ms "
        f"({rep.get('scheduling', 'normal')}) |",
        f"| {r['seconds']:.0f} s at real-time pace, OSC to a local listener (`--method score`) | latency p99 "
        f"{r['latency_ms_p99']:.1f} ms ({r.get('scheduling', 'normal')}); {r['hand_rate_hz_received']:.1f} Hz of "
        f"`/ictus/hand` received |",
    ]


# -- batch (batch.json) --------------------------------------------------------------------------------------
def batch_speed() -> list[str]:
    d = _load("batch.json")
    one, serial = d["workers_1"], d["in_process"]
    loads = [d[k]["load_1min_before"] for k in ("in_process", "workers_1", "workers_2")]
    # the worker processes' own CPU per job beyond the job itself, plus what the client and scheduler spend
    with_workers = one["per_job_cpu_s"] - serial["per_job_cpu_s"] + d["dask_overhead_cpu_per_job_s"]
    ten, hundred = d["estimates"]
    return [
        f"{d['takes']} simulated takes learned, on the 2-core development machine while other jobs ran, load "
        f"{min(loads):.0f}–{max(loads):.0f}): Dask costs {d['dask_overhead_cpu_per_job_s'] * 1000:.0f} ms of CPU "
        f"per job on the client/scheduler side, up to {with_workers * 1000:.0f} ms counting the worker processes' "
        f"own threads ({d['job_cpu_s'] * 1000:.0f}-ms jobs) and the scheduler {d['scheduler_task_s_used'] * 1000:.1f}"
        f" ms per task; 2 workers against 1 gave {d['speedup_2_vs_1']:.2f}× on that saturated machine",
        f"Estimated throughput: {ten['jobs_per_s']:.0f} jobs/s on {ten['machines']} {ten['cores_per_machine']}-core "
        f"machines, {hundred['jobs_per_s']:.0f} jobs/s ({hundred['bound']}-bound) on {hundred['machines']}.",
    ]


# -- robot (bench_robot.json) --------------------------------------------------------------------------------
def robot_speed() -> list[str]:
    d = _load("bench_robot.json")
    names = {
        "panda": "Panda",
        "iiwa14": "iiwa 14",
        "xarm6": "xArm 6",
        "panda_cartesian": "Panda, Cartesian Eq. 1",
    }
    rows = []
    for key, name in names.items():
        r = d["demo"][key]
        rows.append(
            f"| {name} | {r['amplitude_scale']:.2f}× | {r['tracking_rmse_mm']:.2f} / {r['tracking_max_mm']:.2f} | "
            f"{r['goal_error_ms_median']:.1f} / {r['goal_error_ms_p95']:.1f} | {r['joint_speed_peak_ratio']:.0%} | "
            f"{r['limit_violations']} | {r['realtime_factor']:.1f} / {r['realtime_factor_cpu']:.0f} |"
        )
    load = np.mean([d["demo"][k]["load_average"] for k in names])
    return [f"realtime factor by wall clock at load average ≈ {load:.0f} on the 2 cores", *rows]


# -- the bad-input sweep (bad_input_sweep.json) ---------------------------------------------------------------
def sweep_counts() -> list[str]:
    d = _load("bad_input_sweep.json")
    load = d["load_average_1min"]
    return [
        f"A bad-input sweep (`python -m benchmarks.bad_input_sweep`: {d['cli_cases']:,} generated command lines "
        f"over every command and {d['api_cases']:,} Python API calls, each case in its own process) found "
        f"{d['tracebacks']} tracebacks, {d['partial_outputs']} partial outputs, {d['hangs']} hangs, "
        f"{d['escapes']} escapes from the error family, {d['crashes']} crashes and {len(d['inputs_changed'])} "
        f"changed inputs ({len(d['long_runs'])} valid runs past its {d['timeout_s']:.0f} s limit, each finished "
        f"on a re-run; {d['seconds'] / 60:.0f} min wall, {d['case_seconds']['cpu_total'] / 60:.0f} min CPU, "
        f"load average {load['min']:.0f}–{load['max']:.0f} on the 2 cores)."
    ]


CLAIMS: dict[str, Callable[[], list[str]]] = {
    "learn.json: Baum–Welch": baum_welch,
    "learn.json: DTW per pair": dtw_pair,
    "learn.json: stages, 38 cycles, fresh process, archive": learn_stages,
    "benchmark_simulated.json: fit times of GMR, DBA and the rest": fit_times,
    "bench_beats.json: beat table and tracking speed": beats_speed,
    "bench_conduct.json, bench_video.json: conducting and video": conduct_speed,
    "bench_live_pointer.json: live accuracy (the default tracker)": live_accuracy,
    "bench_live_pointer.json, bench_live.json: live cost and latency": live_speed,
    "batch.json: Dask overhead and throughput": batch_speed,
    "bench_robot.json: robot realtime factors": robot_speed,
    "bad_input_sweep.json: the sweep's counts": sweep_counts,
}


def missing(readme: str) -> dict[str, list[str]]:
    """The rendered claims that ``readme`` does not hold (whitespace-normalised), by claim."""
    text = " ".join(readme.split())
    out = {}
    for name, render in CLAIMS.items():
        absent = [c for c in render() if " ".join(c.split()) not in text]
        if absent:
            out[name] = absent
    return out


def main() -> int:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    gaps = missing(readme)
    for name, render in CLAIMS.items():
        for claim in render():
            print(f"{'MISSING' if claim in gaps.get(name, []) else 'ok':8} {name}: {claim}")
    return 1 if gaps else 0


if __name__ == "__main__":
    sys.exit(main())
