"""Interop a control engineer expects: Run.to_xarray() (labelled records, for in-memory, loaded,
memory-mapped, subset, decimated, MDOF and model-reference runs) and skyreach.lti (the design's
transfer functions as scipy.signal / python-control objects), checked against the C++ design
functions, the README's numbers and short simulations."""

import json
import sys

import numpy as np
import pytest
from scipy import signal

import skyreach
from skyreach import lti
from skyreach.analysis import phasor
from skyreach.simulation import _FACTS, CHANNELS, Run

TWO_PI = 2.0 * np.pi
F_GRID = np.logspace(-2, 3, 2001)  # Hz: 0.01-1000 Hz


def short(scenario="paper-10hz", duration=0.3, **overrides):
    return skyreach.simulate(scenario, {"simulation.duration": duration, **overrides})


def response(system, f_hz):
    """A scipy.signal LTI's complex response at f_hz (Hz; freqresp takes rad/s)."""
    _, h = system.freqresp(TWO_PI * np.asarray(f_hz, dtype=float))
    return h


def rel_err(a, b):
    return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1.0)))


# =========================================================================== Run.to_xarray()


@pytest.fixture(scope="module")
def xr():
    return pytest.importorskip("xarray")


def check_dataset(ds, run):
    """ds is run, labelled: every channel with its dims, attrs and the very same array; the facts."""
    assert set(ds.data_vars) == {c for c in run.channels if c != "t"} | {"true_params"}
    widths = {"one": (), "dofs": ("dof",), "actuators": ("actuator",), "parameters": ("parameter",)}
    for name in run.channels:
        if name == "t":
            continue
        v, c = ds[name], CHANNELS[name]
        assert v.dims == ("time", *widths[c.width]), name
        assert v.dtype == run[name].dtype, name
        assert np.shares_memory(v.values, run[name]), name  # no copy
        assert v.attrs["long_name"] == c.description, name
        assert v.attrs.get("units", "") == c.unit, name
    np.testing.assert_array_equal(ds["time"].values, run["t"])
    assert ds["time"].attrs["units"] == "s"
    assert ds["time"].attrs["long_name"] == CHANNELS["t"].description
    assert ds.sizes["time"] == run.rows
    assert list(ds["dof"].values) == list(range(run.n_dof))
    assert list(ds["actuator"].values) == list(range(run.n_actuators))
    assert list(ds["parameter"].values) == run.param_names
    np.testing.assert_array_equal(ds["true_params"].values, run["true_params"])
    assert ds["true_params"].dims == ("parameter",)
    assert ds["true_params"].attrs["units"] == "per N/V"
    for k in _FACTS:
        assert ds.attrs[k] == int(run[k][()]), k
    assert ds.attrs["record_every"] == run.record_every
    assert ds.attrs["engage_index"] == (-1 if run.engage_index is None else run.engage_index)
    assert ds.attrs["sample_rate_hz"] == run.sample_rate_hz
    assert ds.attrs["scenario"] == run.scenario_name
    assert ds.attrs["version"] == skyreach.__version__
    assert ds.attrs["wall_time"] == run.wall_time
    assert json.loads(ds.attrs["config"]) == json.loads(run.config_json)


def test_to_xarray_in_memory_run(xr):
    run = short(duration=5.5)  # engages at 5 s
    ds = run.to_xarray()
    check_dataset(ds, run)
    assert ds["platform_velocity"].attrs == {"long_name": "platform velocity x' (true)", "units": "m/s"}
    assert ds["params"].dims == ("time", "parameter") and list(ds["parameter"].values) == ["k", "c", "m", "f"]
    assert "units" not in ds["engaged"].attrs and ds["engaged"].dtype == bool
    assert ds["regressor_friction_signal"].attrs["units"] == "1"
    assert ds.attrs["engage_index"] == 50000 and ds.attrs["interrupted"] == 0 and ds.attrs["samples"] == 55000
    # status: CF flags from StepStatus; the labels select as users expect
    assert ds["status"].attrs["flag_meanings"].split()[:3] == ["OK", "SATURATED", "DISENGAGED"]
    assert list(ds["status"].attrs["flag_values"][:3]) == [0, 1, 2]
    assert ds["params"].sel(parameter="k").isel(time=-1).item() == run["params"][-1, 0]
    assert ds["platform_velocity"].sel(time=5.0, dof=0).item() == run["platform_velocity"][50000, 0]


def test_to_xarray_netcdf_round_trip(xr, tmp_path):
    """The attrs are netCDF-serialisable (ints, floats, strings): the scipy engine (netCDF3, no
    extra dependency) writes and reads the dataset back."""
    run = short(duration=0.2)
    path = tmp_path / "run.nc"
    run.to_xarray().to_netcdf(path, engine="scipy")
    with xr.open_dataset(path, engine="scipy") as back:
        assert back.attrs["config"] == run.config_json
        assert back.attrs["engage_index"] == -1
        np.testing.assert_array_equal(back["platform_velocity"].values, run["platform_velocity"])
        np.testing.assert_array_equal(back["status"].values, run["status"])
        assert list(back["parameter"].values) == ["k", "c", "m", "f"]


def test_to_xarray_subset_decimated_float32(xr):
    run = short(
        duration=0.5,
        **{
            "simulation.record_every": 10,
            "simulation.record": ["platform_velocity", "params", "status"],
            "simulation.record_dtype": "float32",
        },
    )
    ds = run.to_xarray()
    check_dataset(ds, run)
    assert set(ds.data_vars) == {"platform_velocity", "params", "status", "true_params"}
    assert ds["platform_velocity"].dtype == np.float32 and ds["params"].dtype == np.float32
    assert ds["time"].dtype == np.float64
    assert ds.sizes["time"] == 500 and ds.attrs["record_every"] == 10
    np.testing.assert_allclose(np.diff(ds["time"].values), 10 / run.sample_rate_hz, rtol=1e-9)
    # Run.decimated gives the same dataset as the run that recorded it so (its config says so)
    full = short(duration=0.5)
    dec = full.decimated(10, ["platform_velocity", "params", "status"], "float32").to_xarray()
    xr.testing.assert_equal(dec, ds)
    assert dec.attrs["config"] == ds.attrs["config"]


def test_to_xarray_loaded_and_memory_mapped(xr, tmp_path):
    run = short(duration=0.3, **{"simulation.record_dtype": "float32"})
    expected = run.to_xarray()
    loaded = Run.load(run.save(tmp_path / "run.npz"))
    xr.testing.assert_identical(loaded.to_xarray(), expected)
    check_dataset(loaded.to_xarray(), loaded)

    on_disk = skyreach.simulate(run.scenario, record_dir=tmp_path / "rec")
    opened = Run.open(tmp_path / "rec")
    assert isinstance(opened["platform_velocity"], np.memmap)
    ds = opened.to_xarray()
    check_dataset(ds, opened)  # includes: the variables share the memory-mapped arrays
    xr.testing.assert_equal(ds, expected)  # the same run; only wall_time differs
    assert ds.attrs["config"] == on_disk.config_json
    assert {k: v for k, v in ds.attrs.items() if k != "wall_time"} == {
        k: v for k, v in expected.attrs.items() if k != "wall_time"
    }


def test_to_xarray_mdof(xr):
    run = short("coupled-3dof", duration=0.2)
    ds = run.to_xarray()
    check_dataset(ds, run)
    assert (ds.sizes["dof"], ds.sizes["actuator"], ds.sizes["parameter"]) == (3, 4, 21)
    assert ds["control"].dims == ("time", "actuator") and ds["sigma"].dims == ("time", "dof")
    assert ds["parameter"].values[0] == "K[0,0]" and ds["parameter"].values[-1] == "F[2,2]"
    assert ds["platform_velocity"].sel(dof=2).values.tolist() == run["platform_velocity"][:, 2].tolist()


def test_to_xarray_model_reference(xr):
    run = short(duration=0.2, **{"controller.law": "model_reference"})
    ds = run.to_xarray()
    check_dataset(ds, run)
    assert {"reference_displacement", "reference_velocity"} <= set(ds.data_vars)
    assert ds["reference_velocity"].attrs == {"long_name": "model-reference x_m'", "units": "m/s"}


def test_to_xarray_without_xarray_says_what_to_install(monkeypatch):
    run = short(duration=0.05)
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray now raises ImportError
    with pytest.raises(ImportError, match=r'pip install "skyreach\[sweep\]"'):
        run.to_xarray()


# =========================================================================== skyreach.lti


PAPER = skyreach.load_scenario("paper-10hz")
PAPER_TARGET = skyreach.SkyhookTarget.from_hz(1.2, 0.7)  # paper-10hz's target (controller.target_*)
W_CORRECTED = TWO_PI * 0.5  # paper-10hz's corrected geophone: controller.corrected_frequency_hz = 0.5, zeta 0.7


def test_exported():
    assert skyreach.lti is lti and "lti" in skyreach.__all__
    for fn in (lti.skyhook_target, lti.corrected_geophone, lti.manifold_transmissibility, lti.model_reference_loop):
        assert isinstance(fn(PAPER), signal.TransferFunction)


def test_skyhook_target_is_eq2():
    H = lti.skyhook_target(PAPER)
    assert rel_err(response(H, F_GRID), PAPER_TARGET.transmissibility(F_GRID)) < 1e-13
    np.testing.assert_allclose(H.num, [PAPER_TARGET.kbar], rtol=1e-15)
    np.testing.assert_allclose(H.den, [1.0, PAPER_TARGET.cbar, PAPER_TARGET.kbar], rtol=1e-15)


def test_manifold_matches_the_cpp_binding():
    T = lti.manifold_transmissibility(PAPER)
    want = skyreach.manifold_transmissibility(PAPER_TARGET, W_CORRECTED, 0.7, F_GRID)
    assert rel_err(response(T, F_GRID), want) < 1e-12
    np.testing.assert_allclose(
        np.sort_complex(T.poles), np.sort_complex(skyreach.manifold_poles(PAPER_TARGET, W_CORRECTED, 0.7)), rtol=1e-10
    )
    # the README's "-4.07 degrees at 10 Hz" of the manifold against the ideal skyhook; 1.4 % of |x/x0| at 10 Hz
    lag = np.angle(response(T, [10.0])[0] / PAPER_TARGET.transmissibility(np.array([10.0]))[0], deg=True)
    assert lag == pytest.approx(-4.07, abs=0.005)
    assert abs(response(T, [10.0])[0]) == pytest.approx(0.01440, abs=5e-6)


def test_manifold_per_dof_and_raw_geophone():
    # DOF 1 of an MDOF scenario with a target per DOF: its own 1.5 Hz, 0.6
    sc = skyreach.load_scenario(
        "coupled-3dof",
        {"controller.target_frequency_hz": [1.0, 1.5, 2.0], "controller.target_damping": [0.7, 0.6, 0.8]},
    )
    target = skyreach.SkyhookTarget.from_hz(1.5, 0.6)
    want = skyreach.manifold_transmissibility(target, W_CORRECTED, 0.7, F_GRID)
    assert rel_err(response(lti.manifold_transmissibility(sc, 1), F_GRID), want) < 1e-12
    assert rel_err(response(lti.skyhook_target(sc, dof=1), F_GRID), target.transmissibility(F_GRID)) < 1e-13
    # the raw 5 Hz geophone (correction off): the unstable manifold of the README, +7.9 +- 13.2j rad/s
    raw = PAPER.with_overrides({"controller.geophone_correction": False})
    T = lti.manifold_transmissibility(raw)
    assert (
        rel_err(response(T, F_GRID), skyreach.manifold_transmissibility(PAPER_TARGET, TWO_PI * 5.0, 0.7, F_GRID))
        < 1e-12
    )
    unstable = [p for p in T.poles if p.real > 0]
    assert len(unstable) == 2
    assert unstable[0].real == pytest.approx(7.9, abs=0.05) and abs(unstable[0].imag) == pytest.approx(13.2, abs=0.05)
    assert not skyreach.geophone_stability(PAPER_TARGET, TWO_PI * 5.0, 0.7).stable


def test_corrected_geophone():
    G = lti.corrected_geophone(PAPER)
    # the correction cancels the real geophone's poles: s^2/(s^2 + 2 zeta2 omega2 s + omega2^2)
    assert len(G.den) == 3
    assert rel_err(response(G, F_GRID), skyreach.design.geophone(W_CORRECTED, 0.7).response(F_GRID)) < 1e-13
    # a network that assumes another geophone (5.5 Hz, 0.6) than the real one: the fourth-order product
    sc = PAPER.with_overrides({"controller.geophone_frequency_hz": 5.5, "controller.geophone_damping": 0.6})
    G4 = lti.corrected_geophone(sc)
    want = skyreach.design.geophone(TWO_PI * 5.0, 0.7).response(F_GRID) * skyreach.design.geophone_correction(
        TWO_PI * 5.5, 0.6, W_CORRECTED, 0.7
    ).response(F_GRID)
    assert len(G4.den) == 5 and rel_err(response(G4, F_GRID), want) < 1e-12
    # ... and the manifold with it is K-bar / (G s (s + C-bar) + K-bar)
    s = TWO_PI * 1j * F_GRID
    kbar, cbar = PAPER_TARGET.kbar, PAPER_TARGET.cbar
    assert rel_err(response(lti.manifold_transmissibility(sc), F_GRID), kbar / (want * s * (s + cbar) + kbar)) < 1e-12
    # correction off: the real geophone alone (sensors.geophone_*), not the one the controller assumes
    raw = sc.with_overrides({"controller.geophone_correction": False, "sensors.geophone_frequency_hz": 4.0})
    assert (
        rel_err(
            response(lti.corrected_geophone(raw), F_GRID), skyreach.design.geophone(TWO_PI * 4.0, 0.7).response(F_GRID)
        )
        < 1e-13
    )


def test_corrected_geophone_is_what_the_simulated_controller_sees():
    """v-hat / x' of a simulation before engage (2.5-4.5 s: the platform shaken at 10 Hz, 3x the
    base) against G(10 Hz). Without the anti-aliasing filter, which lti leaves out, they agree to
    1e-5 and 0.002 degrees (measured); with it the 3 kHz, 0.7071 filter adds its -0.27 degrees."""
    g = response(lti.corrected_geophone(PAPER), [10.0])[0]
    assert np.angle(g, deg=True) == pytest.approx(4.014, abs=0.001)  # the corrected geophone's lead at 10 Hz
    for anti_aliasing in (False, True):
        run = short(duration=4.5, **{"sensors.anti_aliasing": anti_aliasing})
        fs = run.sample_rate_hz
        ratio = phasor(run["corrected_velocity"][:, 0], fs, 10.0, 2.5, 4.5) / phasor(
            run["platform_velocity"][:, 0], fs, 10.0, 2.5, 4.5
        )
        want = g * (
            skyreach.design.lowpass2(TWO_PI * 3000.0, 0.7071).response(np.array([10.0]))[0] if anti_aliasing else 1
        )
        assert abs(ratio / want) == pytest.approx(1.0, abs=1e-4)
        assert np.angle(ratio / want, deg=True) == pytest.approx(0.0, abs=0.01)


def test_model_reference_loop_formula_and_readme_numbers():
    T = lti.model_reference_loop(PAPER)
    H, G = response(lti.skyhook_target(PAPER), F_GRID), response(lti.corrected_geophone(PAPER), F_GRID)
    s, lam = TWO_PI * 1j * F_GRID, TWO_PI * 10.0
    assert rel_err(response(T, F_GRID), H * (s + lam) / (G * s + lam)) < 1e-12
    # README: within 0.63 dB of the skyhook at every frequency (0.6350 dB, at 1.46 Hz), 0.32 dB at 10 Hz
    f = np.logspace(-2, 3, 50001)
    db = 20 * np.log10(np.abs(response(T, f) / PAPER_TARGET.transmissibility(f)))
    assert db.max() == pytest.approx(0.6350, abs=5e-5) and db.min() > -1e-6
    assert f[np.argmax(db)] == pytest.approx(1.456, abs=0.002)
    at10 = 20 * np.log10(abs(response(T, [10.0])[0] / PAPER_TARGET.transmissibility(np.array([10.0]))[0]))
    assert at10 == pytest.approx(0.3150, abs=5e-5)
    # "1.3 dB with 5 Hz"
    T5 = lti.model_reference_loop(PAPER.with_overrides({"controller.tracking_bandwidth_hz": 5.0}))
    assert (20 * np.log10(np.abs(response(T5, f) / PAPER_TARGET.transmissibility(f)))).max() == pytest.approx(
        1.308, abs=5e-4
    )


@pytest.mark.parametrize("bandwidth_hz", [0.3, 0.4, 10.0])
def test_model_reference_poles_follow_the_tracking_condition(bandwidth_hz):
    """The poles are the skyhook's and s^3 + Lambda D_g's, stable iff Lambda > omega_g/(2 zeta_g)
    (0.36 Hz here), as the C++ tracking_stability says."""
    T = lti.model_reference_loop(PAPER.with_overrides({"controller.tracking_bandwidth_hz": bandwidth_hz}))
    lam = TWO_PI * bandwidth_hz
    d_g = np.array([1.0, 2 * 0.7 * W_CORRECTED, W_CORRECTED**2])
    want = np.concatenate(
        [np.roots([1.0, PAPER_TARGET.cbar, PAPER_TARGET.kbar]), np.roots(np.polyadd([1, 0, 0, 0], lam * d_g))]
    )
    np.testing.assert_allclose(np.sort_complex(T.poles), np.sort_complex(want), rtol=1e-8)
    stable = bool(np.all(T.poles.real < 0))
    assert stable == skyreach.tracking_stability(lam, W_CORRECTED, 0.7).stable == (bandwidth_hz > 0.36)


def tone_ratio(run, f_hz, t0, t1, num="platform_velocity", den="base_velocity"):
    """Complex 10 Hz platform/base ratio over [t0, t1) from the velocities (for a tone the same as
    the displacements'; the platform's displacement wanders ~1 um at low frequency, whose leakage
    into a 5-s tone fit would move a displacement ratio by ~6 %)."""
    fs = run.sample_rate_hz
    return phasor(run[num][:, 0], fs, f_hz, t0, t1) / phasor(run[den][:, 0], fs, f_hz, t0, t1)


def test_paper_10hz_simulation_agrees_with_the_manifold():
    """paper-10hz engaged at 5 s, platform/base at 10 Hz over 15-20 s against x/x0 on the manifold.

    20 s, not 12: up to ~14 s the adaptation's transient still swings 2-s windows by -6..+7 % and
    +-8 degrees. Measured over 15-20 s (seeds 1-4): |ratio|/|T| = 1.0145-1.0151, phase within
    0.41 degrees of T's, while the ideal skyhook's phase is 4.3-4.5 degrees off (the README's "lags
    by ~4 degrees", which the manifold explains). The 1.5 % is Coulomb friction (README: 1.3 %;
    without friction 1.0017-1.0020, 0.20 degrees), so the bounds: paper-10hz within (1, 1.025) and
    1 degree; without friction 0.5 % and 0.5 degrees."""
    T = response(lti.manifold_transmissibility(PAPER), [10.0])[0]
    H = PAPER_TARGET.transmissibility(np.array([10.0]))[0]
    run = short(duration=20.0)
    r = tone_ratio(run, 10.0, 15.0, 20.0)
    assert 1.0 < abs(r) / abs(T) < 1.025
    assert abs(np.angle(r / T, deg=True)) < 1.0
    assert abs(np.angle(r / H, deg=True)) > 3.5  # the skyhook alone does not explain the phase
    r0 = tone_ratio(short(duration=20.0, **{"plant.friction": 0.0}), 10.0, 15.0, 20.0)
    assert abs(r0 / T) == pytest.approx(1.0, abs=0.005)
    assert abs(np.angle(r0 / T, deg=True)) < 0.5


def test_model_reference_simulation_agrees_with_the_loop():
    """controller.law = "model_reference" (ideal base sensor) over 15-20 s: measured |ratio| within
    0.11 % of |x/x0| on s = 0 and 0.05 degrees (0.8 % without friction, the adaptation then
    drifting), while it is 3.6 % above the ideal skyhook's: bound 1 %, 0.5 degrees."""
    T = response(lti.model_reference_loop(PAPER), [10.0])[0]
    H = PAPER_TARGET.transmissibility(np.array([10.0]))[0]
    r = tone_ratio(short(duration=20.0, **{"controller.law": "model_reference"}), 10.0, 15.0, 20.0)
    assert abs(r / T) == pytest.approx(1.0, abs=0.01)
    assert abs(np.angle(r / T, deg=True)) < 0.5
    assert abs(r / H) > 1.03


def test_scenario_forms_and_plant_independence():
    want = response(lti.manifold_transmissibility(PAPER), F_GRID)
    for form in ("paper-10hz", None, {}, PAPER.to_config(), PAPER):
        assert rel_err(response(lti.manifold_transmissibility(form), F_GRID), want) < 1e-15
    # an identified state-space plant (SDOF m = 1 kg, 12 Hz): the loop on the manifold is the design's
    k, c = (TWO_PI * 12.0) ** 2, 4.5
    A, B = [[0.0, 1.0], [-k, -c]], [[0.0, 0.0, 0.0], [1.0, k, c]]
    C, D = [[1.0, 0.0], [0.0, 1.0]], [[0.0, -1.0, 0.0], [0.0, 0.0, 0.0]]
    ss = PAPER.with_plant(signal.StateSpace(A, B, C, D))
    assert ss.is_state_space
    assert rel_err(response(lti.manifold_transmissibility(ss), F_GRID), want) < 1e-15
    assert (
        rel_err(response(lti.model_reference_loop(ss, 0), F_GRID), response(lti.model_reference_loop(PAPER), F_GRID))
        < 1e-15
    )


@pytest.mark.parametrize(
    "scenario,dof,error,match",
    [
        ("paper-10hz", 1, ValueError, r"^dof: 1 is not a DOF of scenario 'paper-10hz', which has one \(dof = 0\)"),
        ("paper-10hz", -1, ValueError, r"^dof: -1 is not a DOF"),
        ("coupled-3dof", 3, ValueError, r"^dof: 3 .* which has 3 \(dof = 0\.\.2\)"),
        ("paper-10hz", True, TypeError, r"^dof: expected an integer DOF index 0\.\.0, got True \(bool\)"),
        ("paper-10hz", 0.0, TypeError, r"^dof: expected an integer"),
        (42, 0, TypeError, r"^scenario: expected a Scenario"),
        ("no-such-scenario", 0, ValueError, r"unknown scenario 'no-such-scenario'"),
    ],
)
def test_bad_arguments_name_the_argument(scenario, dof, error, match):
    for fn in (lti.skyhook_target, lti.corrected_geophone, lti.manifold_transmissibility, lti.model_reference_loop):
        with pytest.raises(error, match=match):
            fn(scenario, dof)


@pytest.mark.parametrize(
    "fn,key,value",
    [
        (lti.skyhook_target, "controller.target_damping", 0.0),
        (lti.skyhook_target, "controller.target_frequency_hz", [1.2, -1.0, 1.2]),
        (lti.corrected_geophone, "sensors.geophone_frequency_hz", 0.0),
        (lti.corrected_geophone, "controller.corrected_damping", float("nan")),
        (lti.manifold_transmissibility, "controller.corrected_frequency_hz", -0.5),
        (lti.model_reference_loop, "controller.tracking_bandwidth_hz", 0.0),
    ],
)
def test_bad_values_name_the_key(fn, key, value):
    sc = skyreach.load_scenario("coupled-3dof", {key: value})
    with pytest.raises(skyreach.ScenarioError, match=rf"^{key}: must be a finite number > 0") as err:
        fn(sc, 1)
    assert err.value.key == key


def test_python_control_objects():
    control = pytest.importorskip("control")
    f = np.array([0.05, 1.0, 10.0, 300.0])
    for fn in (lti.skyhook_target, lti.corrected_geophone, lti.manifold_transmissibility, lti.model_reference_loop):
        sys_ct = fn(PAPER, python_control=True)
        assert isinstance(sys_ct, control.TransferFunction) and sys_ct.isctime()
        assert rel_err(sys_ct(TWO_PI * 1j * f), response(fn(PAPER), f)) < 1e-12
    T = lti.manifold_transmissibility("coupled-3dof", 2, python_control=True)
    assert control.dcgain(T) == pytest.approx(1.0, rel=1e-12)  # x follows x0 at DC
    np.testing.assert_allclose(
        np.sort_complex(T.poles()), np.sort_complex(skyreach.manifold_poles(PAPER_TARGET, W_CORRECTED, 0.7)), rtol=1e-10
    )


def test_python_control_missing_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match="pip install control"):
        lti.skyhook_target(PAPER, python_control=True)
    assert isinstance(lti.skyhook_target(PAPER), signal.TransferFunction)  # scipy needs nothing more
