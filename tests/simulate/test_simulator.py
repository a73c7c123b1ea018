import numpy as np
import pytest

from ictus.data import Recording
from ictus.errors import ParameterError
from ictus.preprocess import preprocess
from ictus.simulate import MODELS, NO_VARIABILITY, GroundTruth, Simulation, simulate


def test_api_shapes_and_metadata():
    sim = simulate(
        model=1, subject=1, n_bars=40, tempo_bpm=120.0, sample_rate=100.0, lag=0.25, random_state=0
    )
    assert isinstance(sim, Simulation) and isinstance(sim.truth, GroundTruth)
    rec = sim.recording
    assert isinstance(rec, Recording)
    assert rec.hand.shape[1:] == (3, 3) and rec.chest.shape[1:] == (3, 3)
    assert rec.meter == 4 and rec.n_bars == 40
    np.testing.assert_allclose(np.diff(rec.beat_times), 0.5)
    assert rec.beat_times[-1] <= rec.times[-1]
    assert {"model", "subject", "seed", "params"} <= set(rec.metadata)
    assert rec.metadata["seed"] == 0 and rec.metadata["model"] == 1 and rec.metadata["lag"] == 0.25
    tr = sim.truth
    assert tr.t.shape == (200,) and tr.template.shape == (200, 4) and tr.warps.shape == (40, 200)
    np.testing.assert_allclose(tr.t[1] - tr.t[0], 0.01)
    np.testing.assert_allclose(tr.template.mean(axis=0), 0, atol=1e-12)
    assert np.all(np.diff(tr.warps, axis=1) > 0)
    assert tr.hand_plane.shape == (rec.n_frames, 3)


def test_same_seed_same_take_different_seed_differs():
    a = simulate(model=2, subject=3, n_bars=6, random_state=7)
    b = simulate(model=2, subject=3, n_bars=6, random_state=7)
    c = simulate(model=2, subject=3, n_bars=6, random_state=8)
    np.testing.assert_array_equal(a.recording.hand, b.recording.hand)
    np.testing.assert_array_equal(a.truth.warps, b.truth.warps)
    assert not np.allclose(a.recording.hand, c.recording.hand)
    # the subject's template does not depend on the take's seed, but on the subject
    np.testing.assert_array_equal(a.truth.template, c.truth.template)
    d = simulate(model=2, subject=4, n_bars=6, random_state=7)
    assert np.abs(a.truth.template - d.truth.template).max() > 0.005


@pytest.mark.parametrize("model", sorted(MODELS))
def test_ground_truth_matches_noise_free_output(model):
    sim = simulate(model=model, subject=2, n_bars=6, random_state=1, **NO_VARIABILITY)
    g = preprocess(sim.recording)
    tr = sim.truth.template
    # positions: exact up to float error (the chest still sways and turns: projection undoes it)
    np.testing.assert_allclose(g.positions, np.broadcast_to(tr[:, :2], g.positions.shape), atol=1e-9)
    # velocities: the 0.1 s regression filter vs the analytic derivative, within 4 % of the peak speed
    err = np.abs(g.velocities - tr[None, :, 2:]).max()
    assert err < 0.04 * np.abs(tr[:, 2:]).max(), err
    # identity warps
    np.testing.assert_allclose(sim.truth.warps, np.broadcast_to(sim.truth.t / 2.0, (6, 200)), atol=1e-12)


@pytest.mark.parametrize(("model", "meter"), [("3/4-1", 3), (7, 2), (None, 3)])
def test_other_meters_truth_matches_noise_free_output(model, meter):
    sim = simulate(
        model=model, meter=meter if model is None else None, n_bars=6, random_state=1, **NO_VARIABILITY
    )
    rec, tr = sim.recording, sim.truth
    bar = meter * 0.5  # [s] at 120 BPM
    assert rec.meter == meter and rec.n_bars == 6 and rec.beat_times.size == 6 * meter + 1
    np.testing.assert_allclose(np.diff(rec.beat_times), 0.5)
    assert rec.metadata["meter"] == meter and rec.metadata["model_key"] == f"{meter}/4-1"
    assert tr.meter == meter and tr.bar_duration == bar and tr.template.shape == (round(bar * 100), 4)
    np.testing.assert_allclose(tr.goal_times, np.arange(meter) * 0.5)
    np.testing.assert_allclose(tr.extremity_times, np.mod(np.arange(meter) * 0.5 - 0.25, bar))
    g = preprocess(rec, n_samples=tr.t.size)
    assert g.meter == meter and g.shape == (4, round(bar * 100), 4)
    np.testing.assert_allclose(g.goal_times, tr.goal_times)
    np.testing.assert_allclose(g.positions, np.broadcast_to(tr.template[:, :2], g.positions.shape), atol=1e-9)
    err = np.abs(g.velocities - tr.template[None, :, 2:]).max()
    assert err < 0.04 * np.abs(tr.template[:, 2:]).max(), err


def test_4_4_models_are_unchanged_by_the_meter_option():
    a = simulate(model=1, n_bars=4, random_state=0)
    b = simulate(model="4/4-1", meter=4, n_bars=4, random_state=0)
    c = simulate(n_bars=4, random_state=0)
    np.testing.assert_array_equal(a.recording.hand, b.recording.hand)
    np.testing.assert_array_equal(a.recording.hand, c.recording.hand)
    assert a.recording.meter == 4 and a.truth.extremity_times.shape == (4,)


@pytest.mark.parametrize("lag", [0.25, 0.5])
def test_beat_point_comes_lag_seconds_before_the_beat(lag):
    tr = simulate(model=1, n_bars=4, lag=lag, random_state=0, style=0.0, **NO_VARIABILITY).truth
    # model 1: the lowest point is beat 1's extremity, ``lag`` before the bar line (mod 2 s)
    t_low = tr.t[np.argmin(tr.template[:, 1])]
    assert abs(t_low - (2.0 - lag)) < 0.03, t_low
    np.testing.assert_allclose(tr.extremity_times[0], 2.0 - lag)


def test_variability_is_realistic():
    sim = simulate(model=1, n_bars=40, random_state=0)
    g = preprocess(sim.recording, drop_first=0, drop_last=0)
    # warm-up and cool-down cycles are outliers: further from the typical cycle than any inner cycle
    typical = np.median(g.positions[1:-1], axis=0)
    dist = np.sqrt(((g.positions - typical) ** 2).sum(axis=2).mean(axis=1))
    assert dist[0] > dist[1:-1].max() and dist[-1] > dist[1:-1].max()
    # inner cycles vary in size by a few per cent
    size = np.ptp(g.positions[1:-1, :, 1], axis=1)
    assert 0.01 < size.std() / size.mean() < 0.2
    # beat jitter and warp: the true warps depart from identity by tens of ms
    dev = (sim.truth.warps - sim.truth.t / 2.0) * 2.0
    assert 0.01 < dev.std() < 0.08


def test_marker_noise_and_dropouts():
    quiet = simulate(model=1, n_bars=4, random_state=3, noise=0.0)
    noisy = simulate(model=1, n_bars=4, random_state=3)
    sd = (noisy.recording.hand - quiet.recording.hand).std()
    assert 0.00045 < sd < 0.00055
    assert not np.isnan(noisy.recording.hand).any()
    holes = simulate(model=1, n_bars=10, random_state=3, dropout_rate=0.2)
    assert np.isnan(holes.recording.hand).any() and np.isnan(holes.recording.chest).any()


def test_chest_frame_is_not_the_lab_frame():
    sim = simulate(model=1, n_bars=4, random_state=0, heading=25.0)
    chest = sim.recording.chest
    lateral = chest[:, 1] - chest[:, 0]
    lateral /= np.linalg.norm(lateral, axis=1, keepdims=True)
    # the shoulders' line is about 25° off the lab X axis, and it moves (sway, rotation)
    angle = np.degrees(np.arctan2(lateral[:, 1], lateral[:, 0]))
    assert 15 < np.median(np.abs(angle)) < 35 and np.ptp(angle) > 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"model": 9}, "model must be one of"),
        ({"model": "3/4-2"}, "model must be one of"),
        (
            {"model": 6, "meter": 4},
            r"model 6 \(3/4-1\) is a 3/4 pattern but meter=4 was asked; models for 4/4: 1",
        ),
        ({"meter": 5}, "meter must be 2/4, 3/4, 4/4 or 6/8"),
        ({"n_bars": 10**12}, "n_bars must be at most"),
        ({"tempo_bpm": 1e-6}, "tempo_bpm must be between 20 and 400 BPM"),
        ({"sample_rate": 1e9}, "sample_rate must be at most 10000 Hz"),
        ({"n_bars": 900_000}, "more than 1e\\+07; use fewer bars"),
        ({"first_downbeat": "x"}, "unknown simulator parameter"),
        ({"meter": 0}, "meter must be"),
        ({"n_bars": 2}, "n_bars must be >= 3"),
        ({"tempo_bpm": 0}, "tempo_bpm must be a positive"),
        ({"sample_rate": 0.0}, "sample_rate must be a positive"),
        ({"lag": -0.1}, "lag must be"),
        ({"lag": 3.0}, "lag must be shorter than a bar"),
        ({"wobble": 1.0}, "unknown simulator parameter"),
        ({"noise": -1.0}, "noise must be >= 0"),
        ({"warp": 0.7}, "warp must be < 0.5"),
        ({"random_state": "x"}, "random_state"),
        # non-numbers are named, not a bare float() error (found by the bad-input sweep)
        ({"lag": "x"}, "lag must be a number, got 'x'"),
        ({"lag": None}, "lag must be a number"),
        ({"lag": float("nan")}, "lag must be a finite number"),
        ({"noise": [1.0]}, "noise must be a number"),
        ({"warp": b"x"}, "warp must be a number"),
        ({"warp": complex(1, 1)}, "warp must be a number"),
        ({"noise": {}}, "noise must be a number"),
        ({"sway": True}, "sway must be a number"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        simulate(**{"n_bars": 4, **kwargs})


def test_true_warps_explain_the_timing_of_every_cycle():
    timing_only = {**NO_VARIABILITY, "warp": 0.2, "beat_jitter": 0.03}
    sim = simulate(model=4, subject=1, n_bars=8, random_state=5, **timing_only)
    g = preprocess(sim.recording)
    tr = sim.truth
    u = tr.t / tr.bar_duration
    for i, bar in enumerate(g.bars):
        warped = np.column_stack(
            [np.interp(np.mod(tr.warps[bar], 1.0), u, tr.template[:, k], period=1.0) for k in range(2)]
        )
        warped -= warped.mean(axis=0)
        np.testing.assert_allclose(g.positions[i], warped, atol=2e-3)
    # whereas the identity warp does not explain them
    assert np.abs(g.positions - tr.template[None, :, :2]).max() > 0.01


def test_y_up_lab():
    z = simulate(model=1, n_bars=5, random_state=0)
    y = simulate(model=1, n_bars=5, random_state=0, lab_up="y")
    assert y.recording.metadata["lab_up"] == "y"
    np.testing.assert_allclose(y.recording.hand[..., 1], z.recording.hand[..., 2])
    np.testing.assert_allclose(y.recording.chest[..., 2], -z.recording.chest[..., 1])
    np.testing.assert_allclose(preprocess(y.recording).data, preprocess(z.recording).data, atol=1e-9)
    with pytest.raises(ParameterError, match="lab_up must be 'z' or 'y'"):
        simulate(n_bars=4, lab_up="x")
