"""Acceptance: the paper's experiment (section III, Fig. 4 and Fig. 8) in simulation, the controller
on plants and excitations it was not tuned for, the raw 5 Hz geophone against eq. (17), and a
coupled 3-DOF plant.

The measured numbers are printed (run pytest with -s to see them)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import skyreach
from skyreach import _core, analysis

F_BASE = 10.0
SATURATED = int(_core.StepStatus.SATURATED)

# Acceptance after convergence (issue 8, class 10): the platform/target amplitude ratio is read over
# consecutive windows that start after the adaptation's transient, and each must hold on its own.
TOLERANCE = 0.05  # |ratio - 1|, the bound the controller is required to meet
# Largest change between consecutive windows of a settled run. The windows' own scatter (noise,
# friction) is <= 0.011 on the cases below; a run still crossing 1 changes by 0.1-0.2 per window.
DRIFT = 0.02
SCATTER = 0.011


def sine_amplitude(t: np.ndarray, x: np.ndarray, f: float, t0: float, t1: float) -> float:
    """Amplitude of the f-Hz sinusoid in x(t), least squares over the whole periods in [t0, t1]
    (columns sin, cos and a constant)."""
    periods = math.floor((t1 - t0) * f + 1e-9)
    assert periods >= 1
    sel = (t >= t0) & (t < t0 + periods / f)
    w = 2 * np.pi * f * t[sel]
    A = np.column_stack([np.sin(w), np.cos(w), np.ones_like(w)])
    coef, *_ = np.linalg.lstsq(A, x[sel], rcond=None)
    return float(math.hypot(coef[0], coef[1]))


def report(label: str, value: float) -> None:
    print(f"\n[skyreach] {label}: {value:.6g}")


@pytest.fixture(scope="module")
def paper_run() -> skyreach.Run:
    """The full 25 s paper-10hz scenario, run once."""
    run = skyreach.simulate("paper-10hz")
    report("paper-10hz wall time (s)", run.wall_time)
    report("paper-10hz x real time", run.realtime_factor)
    return run


# --------------------------------------------------------------------------- paper-10hz


def test_scenario_is_the_full_paper_run(paper_run: skyreach.Run) -> None:
    sc = paper_run.scenario
    assert sc.name == "paper-10hz"
    assert sc["simulation"]["duration"] == 25.0 and sc["simulation"]["engage_at"] == 5.0
    assert sc["excitation"]["kind"] == "sine" and sc["excitation"]["frequency_hz"] == F_BASE
    assert paper_run.samples == 250000
    assert np.all(np.isfinite(paper_run["platform_velocity"]))


def test_passive_platform_amplifies_the_10hz_base_motion_about_3x(paper_run: skyreach.Run) -> None:
    t = paper_run["t"]
    base = sine_amplitude(t, paper_run["base_velocity"][:, 0], F_BASE, 2.5, 4.5)
    platform = sine_amplitude(t, paper_run["platform_velocity"][:, 0], F_BASE, 2.5, 4.5)
    ratio = platform / base
    report("passive 10 Hz velocity ratio platform/base (2.5-4.5 s)", ratio)
    assert 2.6 <= ratio <= 3.6


def test_platform_reaches_the_skyhook_target(paper_run: skyreach.Run) -> None:
    t = paper_run["t"]
    target = sine_amplitude(t, paper_run["target_velocity"][:, 0], F_BASE, 15.0, 25.0)
    platform = sine_amplitude(t, paper_run["platform_velocity"][:, 0], F_BASE, 15.0, 25.0)
    base = sine_amplitude(t, paper_run["base_velocity"][:, 0], F_BASE, 15.0, 25.0)
    ratio = platform / target
    report("engaged 10 Hz velocity ratio platform/target (15-25 s)", ratio)
    report("engaged 10 Hz velocity ratio platform/base (15-25 s)", platform / base)
    assert abs(ratio - 1.0) <= TOLERANCE
    # settled: within the bound from 5 s after engage (2.5-s windows), and flat over 15-25 s
    report(
        "paper-10hz: engaged s until platform/target stays within 5% (2.5-s windows)",
        _settled_after(paper_run, F_BASE, 2.5),
    )
    assert_settled("paper-10hz", window_ratios(paper_run, F_BASE, 15.0, 25.0, 2.5))
    # the target itself isolates: 1.2 Hz skyhook at 10 Hz transmits ~2%, far below the passive 3x
    assert target / base < 0.1


def test_sigma_is_exactly_zero_at_the_engage_sample(paper_run: skyreach.Run) -> None:
    k = paper_run.engage_index
    assert k == 50000  # t = 5 s at 10 kHz
    sigma = paper_run["sigma"][:, 0]
    assert sigma[k] == 0.0
    # ... and the manifold was not trivially zero before or after
    assert np.all(sigma[k - 100 : k] != 0.0)
    assert np.any(sigma[k + 1 : k + 100] != 0.0)
    assert not paper_run["engaged"][k - 1] and paper_run["engaged"][k]


def test_stiffness_estimate_converges(paper_run: skyreach.Run) -> None:
    names = paper_run.param_names
    assert names == ["k", "c", "m", "f"]
    k_hat = paper_run["params"][-1, 0]
    k_true = paper_run["true_params"][0]
    err = k_hat / k_true - 1.0
    report("final k-hat relative error", err)
    for name, (est, true) in paper_run.final_estimates().items():
        report(f"final {name}-hat (true {true:.6g})", est)
    assert abs(err) <= 0.15
    # estimates start at zero (a-hat(0) = 0) and are held until engage
    k = paper_run.engage_index
    assert np.all(paper_run["params"][:k] == 0.0)


# --------------------------------------------------------------------------- untuned plants and excitations


def _engaged_ratio(run: skyreach.Run, f: float, t0: float, t1: float, dof: int = 0) -> float:
    fs = run.sample_rate_hz
    return analysis.tone_amplitude(
        np.asarray(run["platform_velocity"])[:, dof], fs, f, t0, t1
    ) / analysis.tone_amplitude(np.asarray(run["target_velocity"])[:, dof], fs, f, t0, t1)


def window_ratios(run: skyreach.Run, f: float, t0: float, t1: float, window: float, dof: int = 0) -> list[float]:
    """Platform/target f-Hz amplitude ratio over the consecutive `window`-s windows of [t0, t1)."""
    count = round((t1 - t0) / window)
    assert count >= 2 and math.isclose(t0 + count * window, t1)
    return [_engaged_ratio(run, f, t0 + i * window, t0 + (i + 1) * window, dof) for i in range(count)]


def _settled_after(run: skyreach.Run, f: float, window: float, dof: int = 0) -> float:
    """Seconds after engage from which every later `window`-s ratio is within TOLERANCE (inf: never)."""
    t_e = float(run["t"][run.engage_index])
    count = math.floor((run.duration - t_e) / window + 1e-9)
    ratios = window_ratios(run, f, t_e, t_e + count * window, window, dof)
    inside = [abs(r - 1.0) <= TOLERANCE for r in ratios]
    for i in range(len(inside)):
        if all(inside[i:]):
            return i * window
    return math.inf


def assert_settled(label: str, ratios: list[float]) -> None:
    """The ratio has converged: every window within TOLERANCE, consecutive windows within DRIFT of
    each other, and the last window no further from 1 than the first (beyond the windows' scatter)."""
    report(f"{label}: platform/target per window", ratios[-1])
    print("    " + " ".join(f"{r:.4f}" for r in ratios))
    assert all(abs(r - 1.0) <= TOLERANCE for r in ratios), ratios
    assert max(abs(b - a) for a, b in itertools.pairwise(ratios)) <= DRIFT, ratios
    assert abs(ratios[-1] - 1.0) <= abs(ratios[0] - 1.0) + SCATTER, ratios


# Each case runs until its ratio has settled (measured on 120-200 s runs, engaged at 5 s, 5-s
# windows) and is accepted over the windows after that. The 2 kg plant's damping estimate overshoots
# (c-hat ~70 against 10 N s/m at 10-15 s): its ratio crosses 1 at ~12 s, peaks at 1.14 over 15-25 s
# and stays within 5% only from ~85 s after engage (1.04 at 100 s, 1.01 at 190 s).
@pytest.mark.parametrize(
    ("label", "overrides", "accept_from", "duration", "window"),
    [
        (
            "2 kg, 8 Hz, zeta 0.05, friction 0.05 N, 10 Hz base",
            {"plant.mass": 2.0, "plant.natural_frequency_hz": 8.0, "plant.damping_ratio": 0.05, "plant.friction": 0.05},
            100.0,
            150.0,
            10.0,
        ),
        ("paper plant, 6 Hz base", {"excitation.frequency_hz": 6.0}, 20.0, 40.0, 5.0),
        (
            "0.5 kg, 15 Hz, Stribeck friction, 6 Hz base",
            {
                "plant.mass": 0.5,
                "plant.natural_frequency_hz": 15.0,
                "plant.friction_model": "stribeck",
                "excitation.frequency_hz": 6.0,
            },
            20.0,
            40.0,
            5.0,
        ),
    ],
)
def test_untuned_plants_reach_the_target(
    label: str, overrides: dict[str, object], accept_from: float, duration: float, window: float
) -> None:
    run = skyreach.simulate("paper-10hz", {"simulation.duration": duration, **overrides})
    f = float(run.scenario["excitation"]["frequency_hz"])
    settled = _settled_after(run, f, 5.0)
    report(f"{label}: engaged s until platform/target at {f:g} Hz stays within 5% (5-s windows)", settled)
    assert run.scenario["simulation"]["engage_at"] + settled <= accept_from  # accepted after it settled
    assert_settled(f"{label}, {accept_from:g}-{duration:g} s", window_ratios(run, f, accept_from, duration, window))


def test_random_excitation_reaches_the_target() -> None:
    # Band-limited random base motion (2-40 Hz) on a plant the controller was not tuned for: the
    # platform's transmissibility from the base velocity, against the target skyhook's, over
    # 3-12 Hz (below 3 Hz the 0.5 Hz corrected geophone of eq. (16) departs from the ideal skyhook
    # by design; above 12 Hz see the reported numbers). Settled from 5 s after engage: 1.021 +/- 0.005
    # on the 5-s windows of 120-s runs with seeds 1-3, flat from 10 s to 120 s. An H1 estimate over
    # 5 s of random motion (three 1.6-s segments) scatters by up to +/- 0.012 from window to window,
    # more than the sine cases' SCATTER, so the windows here are 10 s long (scatter <= 0.01 on seeds
    # 1-5), accepted over three of them from 10 s.
    run = skyreach.simulate(
        "paper-10hz",
        {
            "simulation.duration": 40.0,
            "excitation.kind": "random",
            "plant.mass": 2.0,
            "plant.natural_frequency_hz": 8.0,
        },
    )
    t = run["t"]

    def band(t0: float, t1: float, lo: float, hi: float) -> float:
        sel = (t >= t0) & (t < t1)
        # H1 from the base velocity to the platform's and to the target's (Hann, 50 % overlap).
        h = analysis.transfer_function(
            run["base_velocity"][sel, 0],
            np.stack([run["platform_velocity"][sel, 0], run["target_velocity"][sel, 0]]),
            run.sample_rate_hz,
            nperseg=2**14,
        ).band(lo, hi)
        return float(np.mean(np.abs(h.response[0])) / np.mean(np.abs(h.response[1])))

    for lo, hi in ((3, 12), (3, 6), (6, 12), (12, 20), (20, 40)):
        report(f"random base: |T_platform|/|T_target| {lo}-{hi} Hz (10-40 s)", band(10.0, 40.0, lo, hi))
    assert_settled("random base, 3-12 Hz, 10-40 s", [band(t0, t0 + 10.0, 3, 12) for t0 in (10.0, 20.0, 30.0)])


# --------------------------------------------------------------------------- the raw geophone, eq. (17)


def _core_verdict(f_target: float, zeta_target: float, f_g: float, zeta_g: float) -> tuple[bool, bool, bool]:
    """(Routh-Hurwitz, all manifold poles in the left half-plane, eq. (17)) from the core."""
    target = _core.SkyhookTarget.from_hz(f_target, zeta_target)
    wg = 2 * np.pi * f_g
    rh = _core.routh_hurwitz_stable(_core.manifold_characteristic_polynomial(target, wg, zeta_g))
    poles_stable = bool(np.all(np.real(_core.manifold_poles(target, wg, zeta_g)) < 0))
    eq17 = _core.geophone_stability(target, wg, zeta_g).stable
    return bool(rh), poles_stable, bool(eq17)


def test_raw_geophone_is_refused_quoting_eq_17() -> None:
    with pytest.raises(ValueError) as err:
        skyreach.simulate("paper-10hz", {"controller.geophone_correction": False, "simulation.duration": 0.1})
    msg = str(err.value)
    assert msg.startswith("controller.geophone_frequency_hz: ")
    assert "eq. (17)" in msg
    assert "allow_unstable_geophone" in msg
    # a corrected geophone whose corner still violates eq. (17) names corrected_frequency_hz
    with pytest.raises(ValueError, match=r"^controller\.corrected_frequency_hz: .*eq\. \(17\)"):
        skyreach.simulate("paper-10hz", {"controller.corrected_frequency_hz": 1.0, "simulation.duration": 0.1})


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2)))


@pytest.mark.parametrize(
    ("label", "overrides", "f_g"),
    [
        ("raw 5 Hz geophone", {"controller.geophone_correction": False}, 5.0),
        (
            "raw 0.7 Hz geophone",
            {
                "controller.geophone_correction": False,
                "sensors.geophone_frequency_hz": 0.7,
                "controller.geophone_frequency_hz": 0.7,
            },
            0.7,
        ),
        (
            "raw 0.45 Hz geophone",
            {
                "controller.geophone_correction": False,
                "sensors.geophone_frequency_hz": 0.45,
                "controller.geophone_frequency_hz": 0.45,
            },
            0.45,
        ),
        ("5 Hz geophone corrected to 0.5 Hz", {}, 0.5),
    ],
)
def test_geophone_stability_in_simulation_agrees_with_routh_hurwitz(
    label: str, overrides: dict[str, object], f_g: float
) -> None:
    # The loop's geophone corner (raw, or after the correction network) against the 1.2 Hz / 0.7
    # target: eq. (17) puts the boundary at 0.6 Hz.
    rh, poles_stable, eq17 = _core_verdict(1.2, 0.7, f_g, 0.7)
    assert rh == poles_stable == eq17
    run = skyreach.simulate(
        "paper-10hz", {"simulation.duration": 15.0, "controller.allow_unstable_geophone": True, **overrides}
    )
    t = run["t"]
    passive = _rms(run["platform_velocity"][(t >= 4.0) & (t < 5.0), 0])
    late = (t >= 12.0) & (t < 15.0)
    growth = _rms(run["platform_velocity"][late, 0]) / passive
    saturated = float(np.mean(run["status"][late] == SATURATED))
    sigma_late = _rms(run["sigma"][late, 0])
    report(f"{label}: Routh-Hurwitz stable", float(rh))
    report(f"{label}: platform velocity RMS 12-15 s / passive 4-5 s", growth)
    report(f"{label}: saturated fraction 12-15 s", saturated)
    report(f"{label}: sigma RMS 12-15 s (m/s)", sigma_late)
    if rh:
        # stable: isolating (far below the passive motion), sigma near zero, never saturated
        assert growth < 0.2
        assert saturated == 0.0
        assert sigma_late < 1e-5
    else:
        # unstable: the velocity grows past the passive motion, sigma grows, the output saturates
        assert growth > 2.0
        assert saturated > 0.1
        assert sigma_late > 1e-4
        assert float(np.max(np.abs(run["control"][late, 0]))) == pytest.approx(10.0, abs=1e-2)
    if f_g == 5.0:
        assert not rh
        assert growth > 50.0 and saturated > 0.5
        # it diverges from the first moments after engage: sigma leaves 0 and grows
        k = run.engage_index
        assert k is not None and run["sigma"][k, 0] == 0.0
        early = _rms(run["sigma"][k : k + 500, 0])
        report(f"{label}: sigma RMS growth 12-15 s / first 50 ms", sigma_late / early)
        assert sigma_late > 10 * early


# --------------------------------------------------------------------------- coupled 3-DOF plant


def test_coupled_3dof_reaches_the_targets_on_every_dof() -> None:
    sc = skyreach.load_scenario("coupled-3dof")
    assert (sc.n_dof, sc.n_actuators) == (3, 4)
    M, K = np.array(sc["plant"]["M"]), np.array(sc["plant"]["K"])
    assert np.array_equal(M, M.T) and np.array_equal(K, K.T)
    assert np.count_nonzero(M - np.diag(np.diag(M))) > 0 and np.count_nonzero(K - np.diag(np.diag(K))) > 0
    for block in ("stiffness_structure", "damping_structure", "mass_structure"):
        assert sc["controller"][block] == "symmetric"
    # Within 5% from 5 s after engage on every DOF (120-s run: 1.000 +/- 0.005 from 50 s on); the
    # scenario's 20 s are extended to show three settled 5-s windows from 10 s after engage.
    assert float(sc["simulation"]["engage_at"]) == 5.0
    run = skyreach.simulate(sc, {"simulation.duration": 30.0})
    f = float(sc["excitation"]["frequency_hz"])
    for dof in range(3):
        report(
            f"coupled 3-DOF: DOF {dof} engaged s until platform/target stays within 5% (5-s windows)",
            _settled_after(run, f, 5.0, dof),
        )
        report(
            f"coupled 3-DOF: DOF {dof} platform/target at {f:g} Hz (15-30 s)", _engaged_ratio(run, f, 15.0, 30.0, dof)
        )
        assert_settled(f"coupled 3-DOF, DOF {dof}, 15-30 s", window_ratios(run, f, 15.0, 30.0, 5.0, dof))
