"""Issue 10 item 4 through the bindings and the scenario layer: the sensor-fault detectors (clipped,
frozen, spike, disconnected geophone), their statuses and counters, and their errors. Every detector
in detail, both laws and precisions: tests/cpp/test_sensor_faults.cpp; injected faults in closed
loop: tests/python/test_fault_injection.py."""

import numpy as np
import pytest

import skyreach
from skyreach import _core

S = _core.StepStatus
FS = 1e4


def live(samples, seed=1):
    """A live 10 Hz gap and geophone reading with noise of several LSB."""
    rng = np.random.default_rng(seed)
    t = np.arange(samples) / FS
    w = 2 * np.pi * 10.0
    return (
        -5e-6 * np.sin(w * t) + 2e-8 * rng.standard_normal(samples),
        4e-6 * np.cos(w * t) + 3e-8 * rng.standard_normal(samples),
    )


def detecting():
    cfg = _core.ControllerConfig.paper(1)
    cfg.max_relative_displacement = [5e-4]
    cfg.max_geophone_velocity = [0.05]
    cfg.clip_samples = 5
    cfg.frozen_samples = 20
    cfg.max_geophone_slew = [5.0]
    cfg.disconnect_samples = 200
    cfg.disconnect_geophone_range = 1e-8
    cfg.disconnect_gap_range = 1e-6
    return cfg


def test_each_fault_has_its_status_and_counter():
    d, g = live(8000)
    d[2000:2050] = 5e-4  # clipped for 50 samples (slew test off on the gap)
    g[4000:4100] = g[4000]  # frozen for 100 samples
    g[6000] += 0.02  # a one-sample spike
    ctl = _core.Controller(detecting())
    ctl.engage()
    out = ctl.process(d[:, None], g[:, None], engage_at=0)
    st = out["status"]
    clipped = np.flatnonzero(st == int(S.CLIPPED_INPUT))
    frozen = np.flatnonzero(st == int(S.FROZEN_INPUT))
    spike = np.flatnonzero(st == int(S.SPIKE_INPUT))
    assert clipped.tolist() == list(range(2004, 2050))
    assert frozen.tolist() == list(range(4019, 4100))
    assert spike.tolist() == [6000]
    faulted = np.isin(st, [int(S.CLIPPED_INPUT), int(S.FROZEN_INPUT), int(S.SPIKE_INPUT)])
    assert np.all(out["control"][faulted] == 0.0)  # fault_output = zero
    # a-hat held from each detection to its recovery
    for run in (clipped, frozen):
        assert np.array_equal(out["params"][run[0]], out["params"][run[-1]])
    counters = ctl.counters
    assert counters["steps"] == 8000
    assert counters["samples"]["clipped_input"] == 46 and counters["episodes"]["clipped_input"] == 1
    assert counters["samples"]["frozen_input"] == 81 and counters["samples"]["spike_input"] == 1
    assert sum(counters["samples"].values()) == 8000 and counters["trips"] == 0
    assert _core.is_sensor_fault(S.FROZEN_INPUT) and _core.is_fault(S.SPIKE_INPUT)
    assert not _core.is_sensor_fault(S.INPUT_FAULT)


def test_off_by_default_a_constant_reading_is_not_a_fault():
    ctl = _core.Controller(_core.ControllerConfig.paper(1))
    out = ctl.process(np.full((3000, 1), 1e-6), np.zeros((3000, 1)), engage_at=0)
    assert not np.any([_core.is_fault(S(int(s))) for s in out["status"]])


def test_trip_disengages_and_engage_rearms():
    cfg = detecting()
    cfg.disengage_after_faults = 30
    d, g = live(3000)
    g[1000:1500] = g[1000]
    ctl = _core.Controller(cfg)
    out = ctl.process(d[:, None], g[:, None], engage_at=0)
    assert ctl.counters["trips"] == 1 and not ctl.engaged
    st = out["status"]
    # The fault is still reported, disengaged or not (frozen, and the flat geophone is a
    # disconnected one too, until a whole window of live readings has cleared it) ...
    assert np.all([_core.is_sensor_fault(S(int(x))) for x in st[1019:1500]])
    assert np.all(st[1700:] == int(S.DISENGAGED))  # ... and the law stays off once it has gone
    assert np.all(out["control"][1019:] == 0.0)
    ctl.engage()
    ctl.step(1e-6, 1e-7)
    assert ctl.engaged


@pytest.mark.parametrize(
    "field, value",
    [
        ("clip_samples", -1),
        ("clip_fraction", 0.0),
        ("frozen_samples", 1),
        ("max_geophone_slew", [-1.0]),
        ("disconnect_samples", 1),
        ("disengage_after_faults", -2),
    ],
)
def test_bad_settings_name_their_field(field, value):
    cfg = detecting()
    setattr(cfg, field, value)
    with pytest.raises(ValueError, match=f"^{field}: "):
        _core.Controller(cfg)


def test_scenario_keys_reach_the_controller_and_name_themselves():
    sc = skyreach.load_scenario(
        "paper-10hz",
        {
            "controller.frozen_samples": 25,
            "controller.max_displacement_slew": [0.05],
            "controller.disengage_after_faults": 100,
        },
    )
    cfg = sc.to_config()
    cfg.validate()
    c = cfg.controller
    assert c.frozen_samples == 25 and list(c.max_displacement_slew) == [0.05] and c.disengage_after_faults == 100
    with pytest.raises(ValueError) as e:
        skyreach.load_scenario("paper-10hz", {"controller.disconnect_samples": 100}).to_config().validate()
    assert str(e.value).startswith("controller.disconnect_geophone_range:"), str(e.value)
    with pytest.raises(ValueError) as e:
        skyreach.load_scenario("paper-10hz", {"controller.frozen_samples": 2.5})
    assert str(e.value).startswith("controller.frozen_samples:"), str(e.value)
