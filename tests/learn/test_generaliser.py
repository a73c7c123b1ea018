"""KeypointGeneraliser end to end: structure recovery, closeness to the simulator's truth, degenerate inputs."""

from __future__ import annotations

import numpy as np
import pytest
from _synthetic import ellipse, make_gestures, staircase

from ictus.errors import DataError, NotFittedError, ParameterError
from ictus.learn.generaliser import KeypointGeneraliser, as_gestures
from ictus.learn.gesture import GeneralisedGesture


@pytest.fixture(scope="module")
def simulated():
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    sim = simulate(model=1, subject=1, n_bars=40, random_state=0)
    return sim, preprocess(sim.recording)


@pytest.fixture(scope="module")
def fitted(simulated):
    _, g = simulated
    return KeypointGeneraliser(method="paper", random_state=0).fit(g)


def test_fitted_attributes(fitted, simulated):
    _, g = simulated
    est = fitted
    k = est.n_states_
    assert k >= 2 and est.dpgmm_.n_components >= 2
    assert est.states_.shape == (g.n_cycles, g.n_samples)
    assert est.keypoints_.shape == (g.n_cycles, k - 1)
    assert est.time_vector_.shape == (k - 1,)
    assert (np.diff(est.time_vector_) > 0).all() and 0 < est.time_vector_[0] < est.time_vector_[-1] < 2.0
    assert est.reference_.shape == (g.n_samples, 4) and est.warped_.shape == g.shape
    assert est.dtw_keypoints_.shape == (g.n_cycles, k - 1, 4)
    assert isinstance(est.gesture_, GeneralisedGesture) and est.gesture_.method == "keypoint_paper"
    np.testing.assert_allclose(est.gesture_.keypoint_times, est.time_vector_)
    assert set(est.stage_seconds_) == {"dpgmm", "hmm", "viterbi", "reference", "dtw", "spline", "total"}
    assert est.reference_index_ == int(np.argmax(est.hmm_.cycle_log_likelihood))
    assert np.isfinite(est.log_likelihood(g))


def test_learned_trajectory_is_close_to_the_truth(fitted, simulated):
    sim, _ = simulated
    truth = sim.truth.template
    est = fitted.predict(sim.truth.t)
    scale = np.sqrt(np.mean(np.sum(truth[:, :2] ** 2, axis=1)))
    rmse = np.sqrt(np.mean(np.sum((est[:, :2] - truth[:, :2]) ** 2, axis=1)))
    assert rmse < 0.12 * scale  # measured: 0.008 m of 0.163 m (5 %)
    vel_scale = np.sqrt(np.mean(np.sum(truth[:, 2:] ** 2, axis=1)))
    vel_rmse = np.sqrt(np.mean(np.sum((est[:, 2:] - truth[:, 2:]) ** 2, axis=1)))
    assert vel_rmse < 0.3 * vel_scale


def test_gesture_is_periodic_and_round_trips(fitted, tmp_path):
    g = fitted.gesture_
    for nu in range(3):
        np.testing.assert_allclose(g.evaluate(0.0, nu=nu), g.evaluate(g.period - 1e-9, nu=nu), atol=1e-5)
    back = GeneralisedGesture.load(g.save(tmp_path / "g.json"))
    t = np.linspace(-1, 5, 301)
    np.testing.assert_array_equal(back.evaluate(t), g.evaluate(t))
    assert back.metadata["n_states"] == fitted.n_states_


def test_velocity_consistency_is_measured(fitted):
    v = fitted.velocity_consistency()
    assert 0 < v["relative_difference"] < 0.5
    assert v["rms_derivative"] > 0


def test_staircase_recovers_structure():
    g, starts = staircase(n_cycles=10, n_levels=5, seed=1, jitter=2)
    est = KeypointGeneraliser(random_state=0).fit(g)
    assert est.n_states_ == 5
    # time vector close to the true plateau starts (samples -> s)
    assert (
        np.abs(est.time_vector_ - starts * g.bar_duration / g.n_samples).max()
        < 3 * g.bar_duration / g.n_samples
    )


def test_same_seed_same_result():
    g = make_gestures(n_cycles=8, seed=2)
    a = KeypointGeneraliser(random_state=3).fit(g).gesture_
    b = KeypointGeneraliser(random_state=3).fit(g).gesture_
    np.testing.assert_array_equal(a.coefs, b.coefs)
    np.testing.assert_array_equal(a.knots, b.knots)


def test_array_input_and_options():
    g = make_gestures(n_cycles=6, seed=5)
    est = KeypointGeneraliser(
        n_states=6, dtw_window=20, dtw_slope=0.01, velocity_source="derivative", random_state=0
    )
    est.fit(np.array(g.data), bar_duration=2.0)
    assert est.n_states_ == 6 and est.gesture_.velocity_source == "derivative"
    with pytest.raises(ParameterError, match="bar_duration"):
        KeypointGeneraliser().fit(np.array(g.data))


def test_hmmlearn_backend_gives_the_same_gesture():
    g = make_gestures(n_cycles=5, n_samples=100, seed=6)
    a = KeypointGeneraliser(random_state=0, hmm_iter=5).fit(g)
    b = KeypointGeneraliser(random_state=0, hmm_iter=5, hmm_backend="hmmlearn").fit(g)
    np.testing.assert_allclose(a.hmm_.params.means, b.hmm_.params.means, rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(a.states_, b.states_)


def test_open_mode_for_non_periodic_shapes():
    g = make_gestures(n_cycles=6, seed=7)
    est = KeypointGeneraliser(periodic=False, random_state=0).fit(g)
    assert not est.gesture_.periodic
    np.testing.assert_allclose(est.gesture_.position(10.0), est.gesture_.position(g.t[-1]))


# -- degenerate inputs: documented results or clear errors ------------------------------------------------
def test_identical_cycles_warp_to_themselves():
    g = make_gestures(n_cycles=3, seed=8)
    same = g.replace(data=np.repeat(g.data[:1], 5, axis=0), bars=np.arange(5))
    est = KeypointGeneraliser(random_state=0).fit(same)
    np.testing.assert_allclose(est.warped_, np.repeat(est.reference_[None], 5, axis=0))
    assert (est.keypoints_ == est.keypoints_[0]).all()


def test_three_cycles_is_enough():
    g = make_gestures(n_cycles=3, seed=9)
    est = KeypointGeneraliser(random_state=0).fit(g)
    assert est.n_states_ >= 2


def test_constant_signal_is_an_error():
    g = make_gestures(n_cycles=4, seed=10)
    with pytest.raises(DataError, match="constant"):
        KeypointGeneraliser().fit(g.replace(data=np.ones(g.shape)))


def test_one_component_needs_n_states():
    g = make_gestures(n_cycles=4, seed=11)
    with pytest.raises(DataError, match="single segment.*n_states"):
        KeypointGeneraliser(max_components=1).fit(g)
    est = KeypointGeneraliser(max_components=1, n_states=4, random_state=0).fit(g)
    assert est.n_states_ == 4


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"velocity_source": "guess"}, "velocity_source"),
        ({"n_states": 1}, "n_states"),
        ({"n_states": 150}, "too many"),
        ({"min_segment": 0}, "min_segment"),
        ({"hmm_backend": "torch"}, "backend"),
        ({"dtw_window": 10**20}, "dtw_window"),  # its metadata would be an integer no reader accepts
        ({"refine": -1}, "refine"),
        ({"refine": "always"}, "refine"),
        ({"refine_start": "medoid"}, "refine_start"),
        ({"retime_bias": 0}, "retime_bias"),
        ({"retime_bias": "always"}, "retime_bias"),
        ({"dtw_features": "zscore"}, "dtw_features"),
    ],
)
def test_bad_parameters(kwargs, match):
    g = make_gestures(n_cycles=4, seed=12)
    with pytest.raises(ParameterError, match=match):
        KeypointGeneraliser(**kwargs).fit(g)


def test_not_fitted():
    with pytest.raises(NotFittedError, match="fit"):
        KeypointGeneraliser().predict([0.0])


def test_as_gestures_errors():
    with pytest.raises(DataError, match="4 or 6 channels"):
        as_gestures(np.zeros((3, 10, 5)), bar_duration=1.0)


def test_retime_option(simulated):
    sim, g = simulated
    paper = KeypointGeneraliser(method="paper", random_state=0).fit(g)
    est = KeypointGeneraliser(method="paper", random_state=0, retime=True).fit(g)
    assert est.mean_time_.shape == (g.n_samples,) and paper.mean_time_ is None
    assert est.fit_values_.shape == g.shape
    np.testing.assert_allclose(est.gesture_.keypoint_times, paper.gesture_.keypoint_times, atol=0.05)

    def rmse(e):
        v = e.gesture_.position(sim.truth.t)
        return np.sqrt(np.mean(np.sum((v - sim.truth.template[:, :2]) ** 2, axis=1)))

    assert rmse(est) < rmse(paper)  # measured on model 1: 4.9 mm vs 7.1 mm


def test_three_d_channels(tmp_path):
    from ictus.data import CHANNELS_3D
    from ictus.render.learn_figures import plot_spline

    g = make_gestures(n_cycles=5, seed=13)
    depth = 0.05 * np.sin(2 * np.pi * g.t / g.bar_duration)
    rng = np.random.default_rng(0)
    pos_z = depth[None, :, None] + 0.002 * rng.normal(size=(5, g.n_samples, 1))
    vel_z = np.gradient(pos_z, g.t, axis=1)
    data = np.concatenate([g.data[..., :2], pos_z, g.data[..., 2:], vel_z], axis=2)
    g3 = g.replace(data=data, channels=CHANNELS_3D)
    est = KeypointGeneraliser(random_state=0).fit(g3)
    assert est.gesture_.channels == CHANNELS_3D and est.gesture_.position(0.3).shape == (3,)
    fig = plot_spline(est, g3)
    assert len(fig.axes) == 6


@pytest.mark.parametrize("name", ["GShape", "Snake"])  # Multi_Models_* mix several starts: no single mean
def test_real_lasa_demonstrations_open_mode(shared_data, name):
    from ictus.compare.lasa import lasa_gestures, load_lasa

    g = lasa_gestures(load_lasa(name, shared_data / "lasa_handwriting"))
    est = KeypointGeneraliser(periodic=False, random_state=0).fit(g)
    gesture = est.gesture_
    assert not gesture.periodic and gesture.period == pytest.approx(g.t[-1])
    pos = gesture.position(g.t)
    mean = g.data.mean(axis=0)[:, :2]
    size = np.sqrt(np.mean(np.sum((mean - mean.mean(axis=0)) ** 2, axis=1)))
    assert np.sqrt(np.mean(np.sum((pos - mean) ** 2, axis=1))) < 0.1 * size
    # every LASA demonstration ends at the origin
    assert np.linalg.norm(gesture.position(g.t[-1])) < 0.05 * size


def test_params_progress_and_score():
    g = make_gestures(n_cycles=5, seed=14)
    est = KeypointGeneraliser(random_state=1)
    assert est.set_params(max_components=6) is est and est.get_params()["max_components"] == 6
    assert "max_components=6" in repr(est)
    with pytest.raises(ParameterError, match="unknown parameter 'colour'"):
        est.set_params(colour="red")
    calls = []
    est.fit(g, progress=lambda *args: calls.append(args))
    assert calls[-1] == ("learn", 6, 6) and len(calls) == 6
    noisy = g.replace(data=g.data + np.random.default_rng(0).normal(scale=0.05, size=g.shape))
    assert est.log_likelihood(g) > est.log_likelihood(noisy)
    with pytest.raises(DataError, match="channels"):
        est.log_likelihood(np.zeros((3, 10, 6)), bar_duration=1.0)


@pytest.mark.parametrize("seed", [1, 2])
def test_noise_free_cycles_learn(seed):
    # identical noise-free ellipse cycles (singular sample covariance) used to raise scikit-learn's ValueError
    data = ellipse()
    est = KeypointGeneraliser(random_state=seed).fit(data, bar_duration=2.0)
    t = np.arange(200) * 0.01
    err = np.sqrt(np.mean(np.sum((est.gesture_.position(t) - data[0, :, :2]) ** 2, axis=1)))
    assert est.n_states_ >= 4 and err < 1e-3  # measured: 0.1 mm of a 0.2 m ellipse


def test_noise_free_simulated_cycles_learn():
    from ictus.preprocess import preprocess
    from ictus.simulate import NO_VARIABILITY, simulate

    sim = simulate(model=4, subject=1, n_bars=12, random_state=0, **NO_VARIABILITY)
    est = KeypointGeneraliser(random_state=0).fit(preprocess(sim.recording))
    truth = sim.truth.template
    rmse = np.sqrt(np.mean(np.sum((est.predict(sim.truth.t)[:, :2] - truth[:, :2]) ** 2, axis=1)))
    assert rmse < 0.003  # m; measured 0.3 mm


def test_lasa_shape_with_underflowing_cycles_fits_without_floating_point_errors(shared_data, monkeypatch):
    # on Spoon (all 7 demonstrations) one E-step had cycles that left the numpy scaled recursion's safe range (it
    # normalised every 8 steps); the compiled one normalises every step and keeps them. Whatever the scaled pass
    # cannot keep is redone per cycle in log space, and nothing divides by zero or overflows (no warning is
    # silenced); the fallback itself is tested on synthetic underflows in test_hmm.py
    from ictus.compare.lasa import lasa_gestures, load_lasa
    from ictus.learn import hmm

    redone = []
    log_pass = hmm._forward_backward_log
    monkeypatch.setattr(
        hmm, "_forward_backward_log", lambda lb, *a: redone.append(lb.shape[0]) or log_pass(lb, *a)
    )
    g = lasa_gestures(load_lasa("Spoon", shared_data / "lasa_handwriting"))
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        est = KeypointGeneraliser(periodic=False, random_state=0).fit(g)
    assert all(n < g.n_cycles for n in redone)  # per cycle, not the whole batch
    assert np.isfinite(est.hmm_.log_likelihood).all() and np.isfinite(est.log_likelihood(g))


def test_array_input_takes_its_meter():
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model="3/4-1", n_bars=10, random_state=0).recording)
    est = KeypointGeneraliser(random_state=0).fit(np.array(g.data), bar_duration=g.bar_duration, meter=3)
    np.testing.assert_allclose(est.gesture_.goal_times, np.arange(3) * g.bar_duration / 3)
    with pytest.raises(ParameterError, match="differs from the gestures' own meter"):
        KeypointGeneraliser().fit(g, meter=4)


def test_hmm_trains_on_at_most_hmm_max_cycles(simulated):
    _, g = simulated
    every = KeypointGeneraliser(random_state=0, hmm_max_cycles=None).fit(g)
    few = KeypointGeneraliser(random_state=0, hmm_max_cycles=10).fit(g)
    assert g.n_cycles > 10
    # the subset is evenly spread; Viterbi, the reference and DTW still see every cycle
    assert few.states_.shape == every.states_.shape == (g.n_cycles, g.n_samples)
    assert few.warped_.shape[0] == g.n_cycles
    assert abs(few.n_states_ - every.n_states_) == 0
    np.testing.assert_allclose(few.time_vector_, every.time_vector_, atol=0.06)


def test_default_is_retimed_with_knots_at_extrema_and_goals(simulated):
    sim, g = simulated
    paper = KeypointGeneraliser(method="paper", random_state=0).fit(g)
    est = KeypointGeneraliser(random_state=0).fit(g)
    assert est.gesture_.method == "keypoint" and est.mean_time_ is not None
    # every goal point inside the bar is a spline knot, besides the (retimed) state knots, which stay the key points
    for beat in g.goal_times[1:]:
        assert np.min(np.abs(est.gesture_.knots - beat)) < 1e-9
    assert est.gesture_.keypoint_times.size == paper.gesture_.keypoint_times.size
    assert est.gesture_.knots.size > paper.gesture_.knots.size

    def rmse(e):
        v = e.gesture_.position(sim.truth.t)
        return np.sqrt(np.mean(np.sum((v - sim.truth.template[:, :2]) ** 2, axis=1)))

    assert rmse(est) < 0.6 * rmse(paper)
    assert est.refine_changes_.size == 0  # bars: no refinement (measured no better, docs/method.md)
    assert KeypointGeneraliser(method="paper", retime=False, extra_knots=True).get_params()["extra_knots"]


def test_spline_input_is_every_warped_sample(fitted, simulated):
    # the spline is fitted to all warped samples (docs/method.md), not to the DTW key points alone (the literal
    # reading of §3.5 / Fig. 8, measured no better): refitting the warped mean reproduces it
    from ictus.learn.spline import fit_periodic_spline

    _, g = simulated
    _, coefs = fit_periodic_spline(g.t, fitted.warped_.mean(axis=0), fitted.time_vector_, g.bar_duration)
    np.testing.assert_allclose(coefs, fitted.gesture_.coefs, atol=1e-12)


def test_spread_along_the_gesture(fitted, simulated, tmp_path):
    from ictus.learn.gesture import GeneralisedGesture

    _, g = simulated
    gesture = fitted.gesture_
    assert gesture.spread.shape == (g.n_samples, g.n_dims) and (gesture.spread > 0).all()
    direct = np.sqrt(np.mean((fitted.fit_values_ - gesture.evaluate(g.t)[None]) ** 2, axis=0))
    np.testing.assert_allclose(gesture.std(g.t), direct, rtol=1e-9)
    path = gesture.save(tmp_path / "g.json")
    again = GeneralisedGesture.load(path)
    np.testing.assert_allclose(again.spread, gesture.spread)
    # a gesture without spread is written as format version 1, readable by older ictus
    plain = GeneralisedGesture(**{**gesture._fields(), "spread": None})
    assert plain.to_dict()["version"] == 1 and "spread" not in plain.to_dict()["gesture"]
    assert gesture.to_dict()["version"] == 2


def test_default_smooths_with_a_jerk_penalty_and_the_paper_does_not():
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model=1, n_bars=12, random_state=3).recording)
    default = KeypointGeneraliser(random_state=0).fit(g)
    paper = KeypointGeneraliser(method="paper", random_state=0).fit(g)
    plain = KeypointGeneraliser(smoothing=None, random_state=0).fit(g)
    assert default.jerk_penalty_ > 0 and paper.jerk_penalty_ == 0 and plain.jerk_penalty_ == 0
    assert default.gesture_.method == "keypoint" and "smoothing=None" in plain.gesture_.method
    t = np.linspace(0, g.bar_duration, 400, endpoint=False)
    from ictus import metrics

    dt = t[1] - t[0]
    assert metrics.jerk_ms(default.gesture_.position(t), dt=dt) < metrics.jerk_ms(
        plain.gesture_.position(t), dt=dt
    )


def test_open_default_refines_the_reference_until_it_stops_changing(shared_data):
    # open shapes (LASA): the reference becomes the aligned mean, round after round, until it changes by less
    # than REFINE_TOL, and the spline is fitted on the refined average's own time axis, not retimed (docs/method.md);
    # the paper's method and periodic bars never refine
    from ictus.compare.lasa import lasa_gestures, load_lasa
    from ictus.learn import generaliser
    from ictus.learn.dtw import dtw_path

    g = lasa_gestures(load_lasa("GShape", shared_data / "lasa_handwriting"))
    first = KeypointGeneraliser(periodic=False, random_state=0, refine=0).fit(g)
    est = KeypointGeneraliser(periodic=False, random_state=0).fit(g)
    changes = est.refine_changes_
    assert est.gesture_.method == "keypoint" and est.mean_time_ is None
    np.testing.assert_array_equal(est.fit_values_, est.warped_)
    retimed = KeypointGeneraliser(periodic=False, random_state=0, retime=True).fit(g)
    assert retimed.gesture_.method == "keypoint,retime=True" and retimed.mean_time_ is not None
    # the open default's cut-off: SMOOTHING_OPEN harmonics over the movement (docs/method.md)
    from ictus.learn.spline import jerk_penalty

    span = float(g.t[-1] - g.t[0])
    assert est.smoothing_cutoff_ == generaliser.SMOOTHING_OPEN
    assert est.jerk_penalty_ == pytest.approx(
        jerk_penalty(generaliser.SMOOTHING_OPEN / span, g.bar_duration / g.n_samples), rel=1e-12
    )
    assert 1 <= changes.size <= generaliser.REFINE_ROUNDS
    assert (changes[:-1] >= generaliser.REFINE_TOL).all()
    assert changes[-1] < generaliser.REFINE_TOL or changes.size == generaliser.REFINE_ROUNDS
    # the refined reference is closer, under DTW, to the demonstrations than the key-point reference was
    x = np.array(g.data)

    def cost(reference):
        return sum(dtw_path(c, reference)[1] for c in x)

    assert cost(est.reference_) < cost(first.reference_)
    two = KeypointGeneraliser(periodic=False, random_state=0, refine=2).fit(g)
    assert two.refine_changes_.size == 2 and two.gesture_.method == "keypoint,refine=2"
    assert first.gesture_.method == "keypoint,refine=0"
    paper = KeypointGeneraliser(periodic=False, method="paper", random_state=0).fit(g)
    assert paper.refine_changes_.size == 0 and paper.gesture_.method == "keypoint_paper"


@pytest.mark.parametrize("name", ["Multi_Models_1", "GShape"])
def test_open_default_keeps_the_refinement_start_the_cycles_lie_closest_to(shared_data, name):
    # the refinement is a local optimiser: the open default runs it from the key-point reference and from the
    # plain mean and keeps the result with the lower summed DTW cost of the cycles (docs/method.md)
    from ictus.compare.lasa import lasa_gestures, load_lasa

    g = lasa_gestures(load_lasa(name, shared_data / "lasa_handwriting"))
    est = KeypointGeneraliser(periodic=False, random_state=0).fit(g)
    assert set(est.refine_costs_) == {"keypoint", "mean"}
    assert est.refine_start_ == min(est.refine_costs_, key=est.refine_costs_.get)
    assert est.gesture_.metadata["refine_start"] == est.refine_start_
    x = np.array(g.data)
    kept = sum(  # the recorded cost is the cycles' summed local distances along the kept paths
        np.linalg.norm(c[p[:, 0]] - est.reference_[p[:, 1]], axis=1).sum()
        for c, p in zip(x, est.paths_, strict=True)
    )
    assert kept == pytest.approx(est.refine_costs_[est.refine_start_], rel=1e-12)
    # each start alone gives that start's result; the kept one is the default's, to the bit
    for start in ("keypoint", "mean"):
        one = KeypointGeneraliser(periodic=False, random_state=0, refine_start=start).fit(g)
        assert one.refine_costs_ == {start: pytest.approx(est.refine_costs_[start], rel=1e-12)}
        assert one.gesture_.method == f"keypoint,refine_start={start}"
        if start == est.refine_start_:
            np.testing.assert_array_equal(one.gesture_.coefs, est.gesture_.coefs)
    # no refinement (bars, the paper's method, refine=0): nothing to start, the key-point reference is kept
    none = KeypointGeneraliser(periodic=False, random_state=0, refine=0, refine_start="mean").fit(g)
    assert none.refine_start_ == "keypoint" and none.refine_costs_ == {}
    assert none.gesture_.method == "keypoint,refine=0"


def test_open_smoothing_keeps_a_multi_start_average_close_to_its_demonstrations(shared_data):
    # where demonstrations start from several places the refined average passes quickly from one path to the
    # next, and the time-domain jerk penalty blurs those passages: a lighter penalty (a higher cut-off) keeps the
    # learned path closer, under DTW, to the refined average and to the demonstrations, and pays in jerk; the
    # open default's cut-off was raised for it (docs/method.md). Demonstrations of two single-start shapes pooled
    from ictus import metrics
    from ictus.compare.lasa import LasaShape, lasa_gestures, load_lasa
    from ictus.learn import generaliser

    a, b = (load_lasa(name, shared_data / "lasa_handwriting") for name in ("GShape", "CShape"))
    picks = [(a, i) for i in range(4)] + [(b, i) for i in range(3)]
    pooled = LasaShape(
        name="GShape+CShape",
        pos=[s.pos[i] for s, i in picks],
        vel=[s.vel[i] for s, i in picks],
        t=[s.t[i] for s, i in picks],
    )
    g = lasa_gestures(pooled)
    dt = float(g.t[1] - g.t[0])
    fits = {}
    for cutoff in (generaliser.SMOOTHING_OPEN - 1.0, generaliser.SMOOTHING_OPEN):
        est = KeypointGeneraliser(periodic=False, random_state=0, smoothing=cutoff).fit(g)
        assert est.smoothing_cutoff_ == cutoff
        pos = est.gesture_.position(g.t)
        fits[cutoff] = (
            metrics.tw_rmse(pos, est.reference_[:, :2]),
            np.mean([metrics.tw_rmse(pos, c[:, :2]) for c in g.data]),
            metrics.jerk_ms(pos, dt=dt, periodic=False),
        )
    smoother, default = fits[generaliser.SMOOTHING_OPEN - 1.0], fits[generaliser.SMOOTHING_OPEN]
    assert default[0] < smoother[0] and default[1] < smoother[1]
    assert default[2] > smoother[2]
    default_est = KeypointGeneraliser(periodic=False, random_state=0).fit(g)
    assert default_est.smoothing_cutoff_ == generaliser.SMOOTHING_OPEN


def test_default_cut_off_is_read_from_the_cycles():
    # smoothing="risk" (the default for bars): SMOOTHING_RISK_FACTOR x the grid cut-off of least estimated
    # position error, at most the previous default's 2.5 harmonics per beat; a legato circle (model 4, nothing
    # above the 2nd harmonic) gets a lower cut-off than a staccato box (model 3, which stops at its corners); a
    # number is a fixed cut-off (docs/method.md)
    from ictus.learn.generaliser import SMOOTHING_PER_BEAT, SMOOTHING_RISK_FACTOR, SMOOTHING_RISK_GRID
    from ictus.learn.spline import jerk_penalty
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    cut = {}
    for model in (3, 4):
        g = preprocess(simulate(model=model, n_bars=20, random_state=1).recording)
        est = KeypointGeneraliser(random_state=0).fit(g)
        assert est.gesture_.method == "keypoint"
        cut[model] = est.smoothing_cutoff_
        assert (
            cut[model] / SMOOTHING_RISK_FACTOR in SMOOTHING_RISK_GRID or cut[model] == SMOOTHING_PER_BEAT * 4
        )
        assert cut[model] <= SMOOTHING_PER_BEAT * 4  # never less smooth than the previous default
        dt = g.bar_duration / g.n_samples
        assert est.jerk_penalty_ == pytest.approx(jerk_penalty(cut[model] / g.bar_duration, dt), rel=1e-12)
    assert cut[4] < 0.8 * cut[3]
    fixed = KeypointGeneraliser(random_state=0, smoothing=10.0).fit(g)
    assert fixed.smoothing_cutoff_ == 10.0 and fixed.gesture_.method == "keypoint,smoothing=10.0"
    assert KeypointGeneraliser(random_state=0, method="paper").fit(g).smoothing_cutoff_ is None


@pytest.mark.parametrize("model", [1, 6])  # 4/4, 3/4
def test_default_retiming_corrects_the_inverse_warp_bias_on_four_four_bars(model):
    # 4/4 bars: the mean DTW timing corrected to the inverse of the mean warp (dtw.mean_path_time with
    # bias_harmonics); other meters, the paper's method and retime_bias=None: the plain mean (docs/method.md)
    from ictus.learn.dtw import mean_path_time
    from ictus.learn.generaliser import RETIME_BIAS_HARMONICS, RETIME_BIAS_METER
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model=model, n_bars=8, random_state=1).recording)
    est = KeypointGeneraliser(random_state=0).fit(g)
    plain = mean_path_time(est.paths_, g.n_samples)
    on = g.meter == RETIME_BIAS_METER
    expected = mean_path_time(est.paths_, g.n_samples, bias_harmonics=RETIME_BIAS_HARMONICS) if on else plain
    np.testing.assert_array_equal(est.mean_time_, expected)
    assert est.gesture_.method == "keypoint"
    off = KeypointGeneraliser(random_state=0, retime_bias=None).fit(g)
    np.testing.assert_array_equal(off.mean_time_, plain)
    assert off.gesture_.method == ("keypoint,retime_bias=None" if on else "keypoint")
    if on:  # the correction moves the timing (by a fraction of a sample), and the knots with it
        assert 0.01 < np.abs(est.mean_time_ - plain).max() < 2.0
        knots, knots_off = est.gesture_.knots, off.gesture_.knots
        assert knots.shape != knots_off.shape or not np.allclose(knots, knots_off)
    paper = KeypointGeneraliser(method="paper", retime=True, random_state=0).fit(g)
    # (its own paths: the paper's DTW distance is the unweighted one)
    np.testing.assert_array_equal(paper.mean_time_, mean_path_time(paper.paths_, g.n_samples))
    assert paper.gesture_.method == "keypoint_paper,retime=True"
    three = KeypointGeneraliser(random_state=0, retime_bias=3).fit(g)
    np.testing.assert_array_equal(three.mean_time_, mean_path_time(est.paths_, g.n_samples, bias_harmonics=3))
    assert three.gesture_.method == "keypoint,retime_bias=3"


def test_default_balances_positions_and_velocities_in_the_dtw():
    # bars with method="ictus": the DTW's local distance on positions and velocities each scaled to unit total
    # variance (dtw.feature_weights), so the alignment does not depend on the velocities' units; the paper's
    # method, open shapes and dtw_features="raw" keep the unweighted distance (docs/method.md)
    from ictus.learn.dtw import feature_weights, warp_to_reference
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model=5, n_bars=10, random_state=3).recording)
    est = KeypointGeneraliser(random_state=0).fit(g)
    assert est.gesture_.method == "keypoint"
    x = np.asarray(g.data)
    np.testing.assert_array_equal(est.dtw_weights_, feature_weights(x, g.n_spatial))
    warped, paths = warp_to_reference(x, est.reference_, weights=est.dtw_weights_)
    np.testing.assert_array_equal(est.warped_, warped)
    for mine, theirs in zip(est.paths_, paths, strict=True):
        np.testing.assert_array_equal(mine, theirs)
    # velocities in other units (x 7): the same alignment with the balanced distance, not with the raw one
    units = np.r_[np.ones(g.n_spatial), np.full(x.shape[2] - g.n_spatial, 7.0)]
    _, same = warp_to_reference(
        x * units, est.reference_ * units, weights=feature_weights(x * units, g.n_spatial)
    )
    for mine, theirs in zip(est.paths_, same, strict=True):
        np.testing.assert_array_equal(mine, theirs)
    _, raw = warp_to_reference(x, est.reference_)
    _, raw7 = warp_to_reference(x * units, est.reference_ * units)
    assert any(a.shape != b.shape or (a != b).any() for a, b in zip(raw, raw7, strict=True))
    raw_est = KeypointGeneraliser(random_state=0, dtw_features="raw").fit(g)
    assert raw_est.dtw_weights_ is None and raw_est.gesture_.method == "keypoint,dtw_features=raw"
    paper = KeypointGeneraliser(method="paper", random_state=0).fit(g)
    assert paper.dtw_weights_ is None and paper.gesture_.method == "keypoint_paper"
    balanced_paper = KeypointGeneraliser(method="paper", dtw_features="balanced", random_state=0).fit(g)
    assert balanced_paper.gesture_.method == "keypoint_paper,dtw_features=balanced"
