"""The controller as FMI 2.0 and FMI 3.0 co-simulation FMUs (issue 13, the controller's part): fmpy's
validation finds no problem; driven by fmpy with a recorded sensor stream they give outputs
bit-identical to Controller.process; a communication step of 10/fs works and one that is not a
multiple of 1/fs is refused; a bad parameter fails initialization with the logger naming the field;
FMU state round-trips."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach
from skyreach.fmu import FmuError, export_fmu

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402
from fmu_master import Fmu as FmuDriver  # noqa: E402
from fmu_master import refused_at_initialization  # noqa: E402

FS = 1e4
SC = {"simulation.duration": 1.5, "simulation.engage_at": 0.3}


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def fmu_file(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export_fmu(
        "paper-10hz", tmp_path_factory.mktemp("fmu") / f"controller{request.param}.fmu", fmi=request.param
    )


@pytest.fixture(scope="module")
def stream() -> tuple[np.ndarray, np.ndarray]:
    """What the controller read in a closed-loop run of paper-10hz: the gap and geophone samples."""
    run = skyreach.simulate("paper-10hz", SC)
    return np.ascontiguousarray(run["measured_relative_displacement"]), np.ascontiguousarray(run["measured_velocity"])


class Fmu(FmuDriver):
    """The controller FMU through fmpy, with one step of its SDOF loop."""

    def step(self, d: float, g: float, engage: bool, h: float = 1 / FS) -> tuple[float, int, list[float]]:
        self.set_real([self.vr["gap[0]"], self.vr["geophone[0]"]], [d, g])
        self.slave.setBoolean([self.vr["engage"]], [engage])
        self.do_step(h)
        u = self.get_real([self.vr["u[0]"]])[0]
        status = self.get_int([self.vr["status"]])[0]
        a = list(self.get_real([self.vr[f"a_hat[{k}]"] for k in range(4)]))
        return u, status, a


def test_fmpy_validation_finds_no_problem(fmu_file: Path) -> None:
    assert validate_fmu(str(fmu_file)) == []
    md = read_model_description(str(fmu_file))
    names = {v.name: v for v in md.modelVariables}
    assert (
        names["controller.P[0,0]"].start == "100000000000000.0" and names["controller.P[0,0]"].causality == "parameter"
    )
    assert names["controller.kd[0,0]"].unit == "V s/m" and names["controller.sample_rate_hz"].unit == "Hz"
    assert names["controller.projection"].type == "String"
    assert names["controller.clip_samples"].type in ("Integer", "Int32")
    assert names["u[0]"].causality == "output" and names["gap[0]"].causality == "input"
    # Every controller key of the scenario is a parameter.
    for field in skyreach.config_field_names():
        assert any(n == f"controller.{field}" or n.startswith(f"controller.{field}[") for n in names) or (
            np.asarray(getattr(skyreach.load_scenario("paper-10hz").to_config().controller, field)).size == 0
        ), field


def test_outputs_are_bit_identical_to_controller_process(fmu_file: Path, stream: Any, tmp_path: Path) -> None:
    d, g = stream
    k_e = int(SC["simulation.engage_at"] * FS)
    ref = skyreach.Controller(skyreach.load_scenario("paper-10hz").to_config().controller).process(d, g, k_e)
    fmu = Fmu(fmu_file, tmp_path)
    fmu.start()
    n = d.shape[0]
    u, st, a = np.empty(n), np.empty(n, dtype=int), np.empty((n, 4))
    for k in range(n):
        u[k], st[k], a[k] = fmu.step(float(d[k, 0]), float(g[k, 0]), k >= k_e)
    fmu.close()
    np.testing.assert_array_equal(u, ref["control"][:, 0])
    np.testing.assert_array_equal(st, ref["status"])
    np.testing.assert_array_equal(a, ref["params"])
    assert np.abs(u).max() > 0.0 and np.any(st[k_e:] == 0)


def test_a_step_of_ten_samples_and_a_step_that_is_not_a_multiple(fmu_file: Path, stream: Any, tmp_path: Path) -> None:
    d, g = stream
    n = 4000
    k_e = int(SC["simulation.engage_at"] * FS)
    held_d, held_g = np.repeat(d[:n:10], 10, axis=0), np.repeat(g[:n:10], 10, axis=0)  # inputs held 10 samples
    ref = skyreach.Controller(skyreach.load_scenario("paper-10hz").to_config().controller).process(held_d, held_g, k_e)
    fmu = Fmu(fmu_file, tmp_path)
    fmu.start()
    for k in range(0, n, 10):
        u, status, a = fmu.step(float(d[k, 0]), float(g[k, 0]), k >= k_e, h=10 / FS)
        assert u == ref["control"][k + 9, 0] and status == ref["status"][k + 9]
        assert a == ref["params"][k + 9].tolist()
    with pytest.raises(Exception, match="DoStep"):
        fmu.do_step(1.5 / FS)
    fmu.close()


def test_fmu_state_get_and_set(fmu_file: Path, stream: Any, tmp_path: Path) -> None:
    d, g = stream
    fmu = Fmu(fmu_file, tmp_path)
    fmu.start()
    for k in range(3000):
        fmu.step(float(d[k, 0]), float(g[k, 0]), k >= 1000)
    state = fmu.state()
    first = [fmu.step(float(d[k, 0]), float(g[k, 0]), True) for k in range(3000, 3500)]
    fmu.restore(state)
    again = [fmu.step(float(d[k, 0]), float(g[k, 0]), True) for k in range(3000, 3500)]
    fmu.close()
    assert first == again


def test_a_bad_parameter_is_refused_with_the_field_named(fmu_file: Path) -> None:
    # Through fmpy's simulate_fmu, as a user would: kd must be positive definite. The logger's message
    # names the field, as configure() does.
    said = refused_at_initialization(fmu_file, {"controller.kd[0,0]": -1.0})
    assert "controller.kd: k_d must be positive definite" in said, said


def test_export_refuses_what_it_cannot_build(tmp_path: Path) -> None:
    with pytest.raises(FmuError, match=r"^controller.law: "):
        export_fmu(skyreach.load_scenario("paper-10hz", {"controller.law": "model_reference"}), tmp_path / "x.fmu")
    with pytest.raises(FmuError, match=r"^--what: "):
        export_fmu("paper-10hz", tmp_path / "x.fmu", what="plant")
    with pytest.raises(ValueError, match=r"^controller.kd: "):
        export_fmu(skyreach.load_scenario("paper-10hz", {"controller.kd": -1.0}), tmp_path / "x.fmu")
    r = subprocess.run(
        [sys.executable, "-m", "skyreach", "fmu", "--out", str(tmp_path / "c.fmu")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and (tmp_path / "c.fmu").stat().st_size > 10_000, r.stderr


@pytest.mark.parametrize(
    ("scenario", "overrides"),
    [
        # 3 DOF, 4 actuators, coupled stiffness (the built-in coupled-3dof).
        ("coupled-3dof", {"simulation.duration": 0.6, "simulation.engage_at": 0.2}),
        # Another sample rate, 10x the sensor noise, and the robust law's box projection.
        (
            "paper-10hz",
            {
                "simulation.duration": 0.6,
                "simulation.engage_at": 0.2,
                "controller.sample_rate_hz": 8000.0,
                "sensors.anti_aliasing_hz": 2000.0,
                "sensors.gap_noise_density": 1e-9,
                "sensors.geophone_noise_density": 3e-9,
                "controller.projection": "box",
                "controller.projection_min": [0.0, 0.0, -10.0, 0.0],
                "controller.projection_max": [1e5, 100.0, 10.0, 1.0],
            },
        ),
    ],
    ids=["coupled-3dof", "8khz-noisy-box"],
)
@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_other_plants_and_rates_are_bit_identical_too(
    scenario: str, overrides: dict[str, Any], fmi: int, tmp_path: Path
) -> None:
    sc = skyreach.load_scenario(scenario, overrides)
    run = skyreach.simulate(sc)
    d = np.ascontiguousarray(run["measured_relative_displacement"])
    g = np.ascontiguousarray(run["measured_velocity"])
    fs = float(sc.get_key("controller.sample_rate_hz"))
    k_e = int(round(0.2 * fs))
    ref = skyreach.Controller(sc.to_config().controller).process(d, g, k_e)
    fmu = Fmu(export_fmu(sc, tmp_path / "c.fmu", fmi=fmi), tmp_path / "x")
    fmu.start()
    n, r = sc.n_dof, sc.n_actuators
    inputs = [fmu.vr[f"gap[{i}]"] for i in range(n)] + [fmu.vr[f"geophone[{i}]"] for i in range(n)]
    outputs = [fmu.vr[f"u[{j}]"] for j in range(r)]
    u = np.empty((d.shape[0], r))
    for k in range(d.shape[0]):
        fmu.set_real(inputs, [*d[k], *g[k]])
        fmu.slave.setBoolean([fmu.vr["engage"]], [k >= k_e])
        fmu.do_step(1 / fs)
        u[k] = fmu.get_real(outputs)
    fmu.close()
    np.testing.assert_array_equal(u, ref["control"])
    assert np.abs(u).max() > 0.0
