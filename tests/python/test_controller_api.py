"""The controller through the bindings: validation errors, engage, faults, saturation, eq. (17)."""

import math

import numpy as np
import pytest

from skyreach import _core

TWO_PI = 2.0 * np.pi


def paper():
    return _core.ControllerConfig.paper(1)


def refuse(mutate, field, fix=None):
    cfg = paper()
    mutate(cfg)
    with pytest.raises(ValueError) as err:
        _core.Controller(cfg)
    msg = str(err.value)
    assert msg.startswith(field + ":"), msg
    if fix:
        assert fix in msg, msg
    return msg


@pytest.mark.parametrize(
    "field,mutate,fix",
    [
        ("target_frequency_hz", lambda c: setattr(c, "target_frequency_hz", [-1.2]), "must be > 0"),
        ("target_damping", lambda c: setattr(c, "target_damping", [0.0]), "must be > 0"),
        ("geophone_damping", lambda c: setattr(c, "geophone_damping", [math.nan]), "finite"),
        ("corrected_frequency_hz", lambda c: setattr(c, "corrected_frequency_hz", [0.0]), "must be > 0"),
        ("P", lambda c: setattr(c, "P", [1e14, 1e10, -3e8, 1e3]), "must be > 0"),
        (
            "P",
            lambda c: setattr(c, "P", np.array([[1.0, 2.0, 0, 0], [2.0, 1.0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])),
            "positive definite",
        ),
        ("P", lambda c: setattr(c, "P", [1.0, 2.0]), "expected shape (4, 4)"),
        ("kd", lambda c: setattr(c, "kd", [[-3000.0]]), "positive definite"),
        ("B", lambda c: setattr(c, "B", [[0.0]]), "full row rank"),
        ("sample_rate_hz", lambda c: setattr(c, "sample_rate_hz", -1.0), "must be > 0"),
        ("relative_velocity_pole_hz", lambda c: setattr(c, "sample_rate_hz", 4000.0), "raise the sample rate"),
        ("output_max", lambda c: setattr(c, "output_max", [-11.0]), "must exceed output_min"),
        ("initial_estimates", lambda c: setattr(c, "initial_estimates", [0.0, 0.0]), "expected shape (4, 1)"),
        ("corrected_frequency_hz", lambda c: setattr(c, "corrected_frequency_hz", [0.7]), "eq. (17)"),
    ],
)
def test_invalid_configuration_names_field(field, mutate, fix):
    refuse(mutate, field, fix)


def test_bad_enum_strings_are_refused_on_assignment():
    cfg = paper()
    with pytest.raises(ValueError, match="stiffness_structure: must be 'diagonal', 'symmetric' or 'full'"):
        cfg.stiffness_structure = "diag"
    with pytest.raises(ValueError, match="fault_output: must be 'zero' or 'hold_last'"):
        cfg.fault_output = "off"


def test_raw_geophone_refused_unless_opted_in_and_agrees_with_routh_hurwitz():
    cfg = paper()
    cfg.geophone_correction = False
    msg = refuse(lambda c: setattr(c, "geophone_correction", False), "geophone_frequency_hz", "eq. (17)")
    assert "0.24" in msg and "allow_unstable_geophone" in msg
    cfg.allow_unstable_geophone = True
    ctl = _core.Controller(cfg)
    st = ctl.geophone_stability(0)
    assert not st.stable and st.ratio == pytest.approx(0.24)
    target = _core.SkyhookTarget.from_hz(1.2, 0.7)
    assert not _core.routh_hurwitz_stable(_core.manifold_characteristic_polynomial(target, TWO_PI * 5.0, 0.7))
    assert max(p.real for p in _core.manifold_poles(target, TWO_PI * 5.0, 0.7)) > 0
    corrected = _core.Controller(paper()).geophone_stability(0)
    assert corrected.stable and corrected.ratio == pytest.approx(2.4) and corrected.bound == pytest.approx(2.0)
    assert _core.routh_hurwitz_stable(_core.manifold_characteristic_polynomial(target, TWO_PI * 0.5, 0.7))


def stream(n=20_000, fs=1e4, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    d = -5e-6 * np.sin(TWO_PI * 10 * t) + 1e-8 * rng.standard_normal(n)
    g = 4e-6 * np.cos(TWO_PI * 10 * t) + 1e-8 * rng.standard_normal(n)
    return d, g


def test_sigma_zero_at_engage_and_zero_output_before():
    ctl = _core.Controller(paper())
    d, g = stream()
    for k in range(5000):
        assert ctl.step(d[k], g[k]) == _core.StepStatus.DISENGAGED
        assert ctl.output[0] == 0.0
    assert ctl.sigma[0] != 0.0
    ctl.engage()
    assert ctl.step(d[5000], g[5000]) == _core.StepStatus.OK
    assert ctl.sigma[0] == 0.0
    assert ctl.param_names == ["k", "c", "m", "f"]


def test_nan_and_inf_give_fault_finite_output_and_held_estimates():
    ctl = _core.Controller(paper())
    d, g = stream()
    ctl.engage()
    for k in range(3000):
        ctl.step(d[k], g[k])
    before = ctl.estimates.copy()
    for bad in (math.nan, math.inf, -math.inf):
        assert ctl.step(bad, g[3000]) == _core.StepStatus.INPUT_FAULT
        assert np.all(np.isfinite(ctl.output)) and ctl.output[0] == 0.0
        assert ctl.step(d[3000], bad) == _core.StepStatus.INPUT_FAULT
    np.testing.assert_array_equal(ctl.estimates, before)
    assert ctl.step(d[3001], g[3001]) == _core.StepStatus.OK
    assert ctl.sigma[0] == 0.0  # re-seated on recovery
    assert _core.is_fault(_core.StepStatus.INPUT_FAULT) and not _core.is_fault(_core.StepStatus.SATURATED)


def test_batch_process_equals_per_sample_steps():
    d, g = stream(8000)
    a = _core.Controller(paper())
    out = a.process(d.reshape(-1, 1), g.reshape(-1, 1), engage_at=1000)
    b = _core.Controller(paper())
    u = np.empty(len(d))
    for k in range(len(d)):
        if k == 1000:
            b.engage()
        b.step(d[k], g[k])
        u[k] = b.output[0]
    np.testing.assert_array_equal(out["control"][:, 0], u)
    np.testing.assert_array_equal(out["params"][-1], b.estimates)
    assert out["status"][999] == int(_core.StepStatus.DISENGAGED) and out["status"][1000] == int(_core.StepStatus.OK)


def test_saturation_is_reported_and_clamped():
    cfg = paper()
    cfg.output_min, cfg.output_max = [-0.5], [0.5]
    ctl = _core.Controller(cfg)
    ctl.engage()
    ctl.step(0.0, 0.0)
    assert ctl.step(0.0, 0.01) == _core.StepStatus.SATURATED
    assert ctl.output[0] == -0.5


def test_step_checks_sizes():
    ctl = _core.Controller(_core.ControllerConfig.paper(2))
    with pytest.raises(ValueError, match="need 2 entries"):
        ctl.step(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="scalars are for 1 DOF"):
        ctl.step(0.0, 0.0)
    assert ctl.step(np.zeros(2), np.zeros(2)) == _core.StepStatus.DISENGAGED


def test_paper_config_for_any_layout_has_block_gains():
    cfg = _core.ControllerConfig.paper(3, "symmetric", "diagonal", "full", True)
    assert cfg.parameter_count() == 6 + 3 + 9 + 3
    diag = np.diag(cfg.P)
    np.testing.assert_array_equal(diag[:6], 1e14)
    np.testing.assert_array_equal(diag[6:9], 1e10)
    np.testing.assert_array_equal(diag[9:18], 3e8)
    np.testing.assert_array_equal(diag[18:], 1e3)
    assert _core.Controller(cfg).param_names[:2] == ["K[0,0]", "K[0,1]"]
    with pytest.raises(ValueError, match="mass_structure: must be"):
        _core.ControllerConfig.paper(2, mass_structure="sym")
