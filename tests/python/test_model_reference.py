"""The model-reference controller through the bindings: validation errors (with the "law." prefix),
e = s = 0 at engage, faults on any of its three inputs, batch processing, the reference model's
response, and ControllerConfig.adaptation for both controllers."""

import copy
import math

import numpy as np
import pytest

import skyreach
from skyreach import _core

TWO_PI = 2.0 * np.pi


def paper():
    return _core.ModelReferenceConfig.paper(1)


def refuse(mutate, field, fix=None):
    cfg = paper()
    mutate(cfg)
    with pytest.raises(ValueError) as err:
        _core.ModelReferenceController(cfg)
    msg = str(err.value)
    assert msg.startswith(field + ":"), msg
    if fix:
        assert fix in msg, msg
    return msg


def set_law(name, value):
    return lambda c: setattr(c.law, name, value)


@pytest.mark.parametrize(
    "field,mutate,fix",
    [
        ("law.kd", set_law("kd", [[-3000.0]]), "positive definite"),
        ("law.P", set_law("P", [1e14, 1e10, -3e8, 1e3]), "must be > 0"),
        ("law.P", set_law("P", [1.0, 2.0]), "expected shape (4, 4)"),
        ("law.target_frequency_hz", set_law("target_frequency_hz", [-1.2]), "must be > 0"),
        ("law.B", set_law("B", [[0.0]]), "full row rank"),
        ("law.sample_rate_hz", set_law("sample_rate_hz", -1.0), "must be > 0"),
        ("law.output_max", set_law("output_max", [-11.0]), "must exceed output_min"),
        ("tracking_bandwidth_hz", lambda c: setattr(c, "tracking_bandwidth_hz", [-10.0]), "must be > 0"),
        ("tracking_bandwidth_hz", lambda c: setattr(c, "tracking_bandwidth_hz", [math.nan]), "finite"),
        ("tracking_bandwidth_hz", lambda c: setattr(c, "tracking_bandwidth_hz", [10.0, 10.0]), "expected shape (1, 1)"),
        ("tracking_bandwidth_hz", lambda c: setattr(c, "tracking_bandwidth_hz", [600.0]), "fs/20"),
        ("tracking_bandwidth_hz", lambda c: setattr(c, "tracking_bandwidth_hz", [0.3]), "omega_g/(2 zeta_g)"),
    ],
)
def test_invalid_configuration_names_field(field, mutate, fix):
    refuse(mutate, field, fix)


def test_geophone_condition_is_the_tracking_one_not_eq17():
    cfg = paper()
    cfg.law.geophone_correction = False  # raw 5 Hz: eq. (17) refuses it for the model-reaching law
    with pytest.raises(ValueError, match="^geophone_frequency_hz: .*eq. \\(17\\)"):
        _core.Controller(cfg.law)
    ctl = _core.ModelReferenceController(cfg)  # 10 Hz > 5 Hz / (2 * 0.7)
    st = ctl.tracking_stability(0)
    assert st.stable and st.ratio == pytest.approx(2.0) and st.bound == pytest.approx(1.0 / 1.4)
    cfg.tracking_bandwidth_hz = [3.5]
    msg = refuse(
        lambda c: (setattr(c.law, "geophone_correction", False), setattr(c, "tracking_bandwidth_hz", [3.5])),
        "tracking_bandwidth_hz",
        "3.571",
    )
    assert "law.allow_unstable_geophone" in msg
    cfg.law.allow_unstable_geophone = True
    assert not _core.ModelReferenceController(cfg).tracking_stability(0).stable
    free = _core.tracking_stability(TWO_PI * 3.5, TWO_PI * 5.0, 0.7)
    assert not free.stable and free.ratio == pytest.approx(0.7)


def test_paper_config_and_construction_from_a_law():
    cfg = _core.ModelReferenceConfig.paper(3, "symmetric", "diagonal", "full", True)
    assert cfg.law.parameter_count() == 6 + 3 + 9 + 3
    np.testing.assert_array_equal(np.diag(cfg.law.P)[:6], 1e14)
    np.testing.assert_array_equal(cfg.tracking_bandwidth_hz, [10.0] * 3)
    assert _core.ModelReferenceConfig.paper_tracking_bandwidth_hz == 10.0
    ctl = _core.ModelReferenceController(cfg)
    assert ctl.param_names[:2] == ["K[0,0]", "K[0,1]"] and ctl.dofs == 3 and ctl.parameters == 21
    np.testing.assert_allclose(ctl.tracking_bandwidth, TWO_PI * 10.0)
    law = _core.ControllerConfig.paper(2)
    from_law = _core.ModelReferenceConfig(law)
    np.testing.assert_array_equal(from_law.tracking_bandwidth_hz, [10.0, 10.0])
    assert from_law.law.parameter_count() == 8
    with pytest.raises(ValueError, match="mass_structure: must be"):
        _core.ModelReferenceConfig.paper(2, mass_structure="sym")
    # law is edited in place; copies are deep.
    c = paper()
    c.law.kd = [[2000.0]]
    assert c.law.kd[0, 0] == 2000.0
    d = copy.deepcopy(c)
    d.law.kd = [[1000.0]]
    assert c.law.kd[0, 0] == 2000.0 and c.copy().law.kd[0, 0] == 2000.0
    assert skyreach.ModelReferenceController is _core.ModelReferenceController


def stream(n=20_000, fs=1e4, seed=1):
    """A still platform on a 10 Hz base sine: d = -x0, geophone ~ 0, v0 = x0'."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    d = -5e-6 * np.sin(TWO_PI * 10 * t) + 1e-8 * rng.standard_normal(n)
    g = 1e-8 * rng.standard_normal(n)
    v0 = 5e-6 * TWO_PI * 10 * np.cos(TWO_PI * 10 * t)
    return d, g, v0


def test_errors_zero_at_engage_and_zero_output_before():
    ctl = _core.ModelReferenceController(paper())
    d, g, v0 = stream()
    for k in range(5000):
        assert ctl.step(d[k], g[k], v0[k]) == _core.StepStatus.DISENGAGED
        assert ctl.output[0] == 0.0
    assert ctl.sigma[0] != 0.0 and ctl.tracking_error[0] != 0.0
    ctl.engage()
    assert ctl.step(d[5000], g[5000], v0[5000]) == _core.StepStatus.OK
    assert ctl.sigma[0] == 0.0 and ctl.tracking_error[0] == 0.0 and ctl.tracking_error_rate[0] == 0.0
    assert ctl.reference_displacement[0] == d[5000]
    assert ctl.reference_velocity[0] == ctl.corrected_velocity[0]
    ctl.step(d[5001], g[5001], v0[5001])
    lam = TWO_PI * 10.0
    assert ctl.sigma[0] == pytest.approx(ctl.tracking_error_rate[0] + lam * ctl.tracking_error[0], rel=1e-12)
    # The regressor's mass column is the reference acceleration x_r'' = v_m' - Lambda e'.
    y = ctl.regressor()
    assert y.shape == (1, 4)
    assert y[0, 2] == pytest.approx(ctl.reference_acceleration[0] - lam * ctl.tracking_error_rate[0], rel=1e-12)


@pytest.mark.parametrize("which", [0, 1, 2])
def test_non_finite_input_faults_holds_states_and_reseats(which):
    ctl = _core.ModelReferenceController(paper())
    d, g, v0 = stream()
    ctl.engage()
    for k in range(3000):
        ctl.step(d[k], g[k], v0[k])
    before = ctl.estimates.copy()
    reference = ctl.reference_displacement.copy()
    for bad in (math.nan, math.inf, -math.inf):
        args = [d[3000], g[3000], v0[3000]]
        args[which] = bad
        assert ctl.step(*args) == _core.StepStatus.INPUT_FAULT
        assert ctl.output[0] == 0.0
    np.testing.assert_array_equal(ctl.estimates, before)
    np.testing.assert_array_equal(ctl.reference_displacement, reference)
    assert ctl.step(d[3001], g[3001], v0[3001]) == _core.StepStatus.OK
    assert ctl.sigma[0] == 0.0  # re-seated on recovery


def test_batch_process_equals_per_sample_steps():
    d, g, v0 = stream(8000)
    a = _core.ModelReferenceController(paper())
    out = a.process(d.reshape(-1, 1), g.reshape(-1, 1), v0.reshape(-1, 1), engage_at=1000)
    b = _core.ModelReferenceController(paper())
    u = np.empty(len(d))
    e = np.empty(len(d))
    for k in range(len(d)):
        if k == 1000:
            b.engage()
        b.step(d[k], g[k], v0[k])
        u[k] = b.output[0]
        e[k] = b.tracking_error[0]
    np.testing.assert_array_equal(out["control"][:, 0], u)
    np.testing.assert_array_equal(out["tracking_error"][:, 0], e)
    np.testing.assert_array_equal(out["params"][-1], b.estimates)
    np.testing.assert_array_equal(out["reference_velocity"][-1], b.reference_velocity)
    assert set(out) == {
        "control",
        "params",
        "status",
        "sigma",
        "tracking_error",
        "reference_displacement",
        "reference_velocity",
    }
    assert out["status"][999] == int(_core.StepStatus.DISENGAGED) and out["status"][1000] == int(_core.StepStatus.OK)
    with pytest.raises(ValueError, match="must all be \\(samples, 1\\)"):
        a.process(d.reshape(-1, 1), g.reshape(-1, 1), v0[:-1].reshape(-1, 1))


def test_reference_model_is_the_ideal_skyhook_at_10_hz():
    # Disengaged, the reference runs on v0 alone: v_m = kbar / (s^2 + cbar s + kbar) v0.
    fs, f = 1e4, 10.0
    t = np.arange(int(6 * fs)) / fs
    v0 = np.cos(TWO_PI * f * t).reshape(-1, 1)
    zeros = np.zeros_like(v0)
    out = _core.ModelReferenceController(paper()).process(zeros, zeros, v0)
    last = slice(int(4 * fs), None)  # the 1.2 Hz, zeta 0.7 transient has decayed (exp(-5.3 t))
    basis = np.column_stack([np.cos(TWO_PI * f * t[last]), -np.sin(TWO_PI * f * t[last])])
    re, im = np.linalg.lstsq(basis, out["reference_velocity"][last, 0], rcond=None)[0]
    expected = complex(_core.SkyhookTarget.from_hz(1.2, 0.7).transmissibility(np.array([f]))[0])
    assert abs(complex(re, im) / expected - 1.0) < 1e-5  # Tustin warping: 2 (w T)^2 / 12 = 6.6e-6


def test_step_checks_sizes():
    ctl = _core.ModelReferenceController(_core.ModelReferenceConfig.paper(2))
    with pytest.raises(ValueError, match="need 2 entries, got 3, 2 and 2"):
        ctl.step(np.zeros(3), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="scalars are for 1 DOF"):
        ctl.step(0.0, 0.0, 0.0)
    assert ctl.step(np.zeros(2), np.zeros(2), np.zeros(2)) == _core.StepStatus.DISENGAGED


def test_saturation_is_reported_and_clamped():
    cfg = paper()
    cfg.law.output_min, cfg.law.output_max = [-0.5], [0.5]
    ctl = _core.ModelReferenceController(cfg)
    ctl.engage()
    ctl.step(0.0, 0.0, 0.0)
    assert ctl.step(0.0, 0.01, 0.0) == _core.StepStatus.SATURATED
    assert ctl.output[0] == -0.5


def test_adaptation_off_holds_the_initial_estimates_in_both_controllers():
    law = _core.ControllerConfig.paper(1)
    assert law.adaptation is True
    law.adaptation = False
    law.initial_estimates = [1.2 * 5685.0, 1.2 * 4.5, 1.2, 0.0]  # the "20% parameter error" baseline
    law.P = [1.0, -1.0, 0.0, 1.0]  # not used: any values of the right shape are accepted
    d, g, v0 = stream(5000)
    reaching = _core.Controller(law)
    out = reaching.process(d.reshape(-1, 1), g.reshape(-1, 1), engage_at=100)
    np.testing.assert_array_equal(out["params"][-1], law.initial_estimates)
    cfg = _core.ModelReferenceConfig(law)
    mr = _core.ModelReferenceController(cfg)
    out = mr.process(d.reshape(-1, 1), g.reshape(-1, 1), v0.reshape(-1, 1), engage_at=100)
    np.testing.assert_array_equal(out["params"][-1], law.initial_estimates)
    assert np.abs(out["control"][-1000:, 0]).max() > 0.0
    law.P = [1.0, 2.0]
    with pytest.raises(ValueError, match="^P: expected shape \\(4, 4\\)"):
        _core.Controller(law)
    cfg.law.P = [1.0, 2.0]
    with pytest.raises(ValueError, match="^law.P: expected shape \\(4, 4\\)"):
        _core.ModelReferenceController(cfg)
