"""Issue 8, class 2, through the bindings: huge finite samples are input faults, like NaN, and the
controller goes on by itself (the C++ side, every type and channel: tests/cpp/test_recovery.cpp)."""

import math

import numpy as np
import pytest

from skyreach import _core
from skyreach.scenario import load_scenario

S = _core.StepStatus
FS = 1e4


def stream(samples=3000):
    t = np.arange(samples) / FS
    w = 2 * np.pi * 10.0
    return -5e-6 * np.sin(w * t), 4e-6 * np.cos(w * t), 5e-6 * w * np.cos(w * t)


def drive(ctl, d, g, v0=None, bad=None, bad_at=(), channel=0):
    """Steps through the stream (engaged from sample 100) with `bad` on `channel` at `bad_at`."""
    out, st = [], []
    for k in range(len(d)):
        if k == 100:
            ctl.engage()
        x = [d[k], g[k]] + ([] if v0 is None else [v0[k]])
        if k in bad_at:
            x[channel] = bad
        st.append(ctl.step(*x))
        out.append(float(ctl.output[0]))
    return np.array(out), st


@pytest.mark.parametrize("mode", ["zero", "hold_last"])
@pytest.mark.parametrize("value", [1e308, -1e100, 1e38, 20.0])  # 20: beyond 1 m and 10 m/s
@pytest.mark.parametrize("channel", [0, 1])
def test_huge_samples_are_input_faults_like_nan(mode, value, channel):
    cfg = _core.ControllerConfig.paper(1)
    cfg.fault_output = mode
    d, g, _ = stream()
    bad_at = {1000, 1001} | set(range(1500, 1550))
    out, st = drive(_core.Controller(cfg), d, g, bad=value, bad_at=bad_at, channel=channel)
    twin, st_twin = drive(_core.Controller(cfg), d, g, bad=math.nan, bad_at=bad_at, channel=channel)
    assert st == st_twin and np.array_equal(out, twin)
    assert all(st[k] == S.INPUT_FAULT for k in bad_at)
    assert all(s in (S.OK, S.SATURATED) for k, s in enumerate(st[100:], 100) if k not in bad_at)
    assert np.all(np.isfinite(out)) and np.all(np.abs(out) <= 10.0)
    if mode == "zero":
        assert all(out[k] == 0.0 for k in bad_at)
    else:  # held during the fault, not for good
        assert out[1549] == out[1499] and out[1550] != out[1499]


def test_model_reference_base_velocity_out_of_range():
    cfg = _core.ModelReferenceConfig.paper(1)
    d, g, v0 = stream()
    out, st = drive(_core.ModelReferenceController(cfg), d, g, v0, bad=1e308, bad_at={1000, 1001}, channel=2)
    assert st[1000] == st[1001] == S.INPUT_FAULT and out[1000] == 0.0
    assert all(s in (S.OK, S.SATURATED) for s in st[1002:])


def test_widened_range_numeric_fault_recovers():
    cfg = _core.ControllerConfig.paper(1)
    cfg.max_relative_displacement = [1.7e308]
    d, g, _ = stream()
    out, st = drive(_core.Controller(cfg), d, g, bad=1e308, bad_at={1000, 1001})
    assert st[1000] == S.NUMERIC_FAULT and out[1000] == 0.0
    assert all(s in (S.OK, S.SATURATED) for s in st[1004:])  # within 3 samples, no reset()
    assert np.all(np.isfinite(out))


def test_range_fields():
    cfg = _core.ControllerConfig.paper(2)
    assert cfg.max_relative_displacement.size == 0  # the default, 1 m, on every DOF
    cfg.max_relative_displacement = [1e-3, 2e-3]
    cfg.max_geophone_velocity = [0.0, 1.0]
    with pytest.raises(ValueError, match=r"^max_geophone_velocity: DOF 0: .* > 0"):
        _core.Controller(cfg)
    cfg.max_geophone_velocity = [1.0]
    with pytest.raises(ValueError, match=r"^max_geophone_velocity: needs one bound per DOF \(2\)"):
        _core.Controller(cfg)
    one = _core.ControllerConfig.paper(1)
    one.max_relative_displacement = [1e-3]
    ctl = _core.Controller(one)
    ctl.engage()
    assert ctl.step(2e-3, 0.0) == S.INPUT_FAULT
    assert ctl.step(0.5e-3, 0.0) in (S.OK, S.SATURATED)


def test_scenario_keys_reach_the_controller():
    s = load_scenario(
        "paper-10hz", ["controller.max_relative_displacement=5e-4", "controller.max_geophone_velocity=2e-3"]
    )
    cfg = s.to_config()
    assert list(cfg.controller.max_relative_displacement) == [5e-4]
    assert list(cfg.controller.max_geophone_velocity) == [2e-3]
    assert cfg.controller.max_base_velocity.size == 0
    again = type(s).from_config(cfg).to_config()
    assert list(again.controller.max_relative_displacement) == [5e-4]
    assert load_scenario("paper-10hz").to_config().controller.max_relative_displacement.size == 0


@pytest.mark.parametrize(
    "gain, derived",
    [
        ("sensors.gap_gain", "controller.max_relative_displacement"),
        ("sensors.geophone_gain", "controller.max_geophone_velocity"),
    ],
)
def test_a_range_derived_from_a_gain_names_the_gain(gain, derived):
    # The simulator derives the plausible range as sensors.adc_range / gain where the scenario leaves
    # it unset: a gain that makes it overflow the controller's float names the gain, which the user
    # set, and says which range it derived; the same gain with the range given is fine.
    import skyreach

    over = {gain: 1e-40, "controller.precision": "float", "simulation.duration": 0.01}
    with pytest.raises(
        ValueError,
        match=rf"^{gain}: gives the controller's plausible range {derived} = "
        rf"sensors\.adc_range / {gain}, which it refuses \(.*overflows",
    ):
        skyreach.simulate("paper-10hz", over)
    skyreach.simulate("paper-10hz", {**over, derived: [1e-2]})
