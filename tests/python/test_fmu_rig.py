"""The rig as FMI 2.0 and FMI 3.0 co-simulation FMUs, and the controller FMU in closed loop with it
(issue 13, the rig's part): fmpy's validation finds no problem; a Gauss-Seidel co-simulation of the two
FMUs over fmpy with a step of 1/fs reproduces ``skyreach simulate`` bit for bit, on paper-10hz (all
25 s of it), the coupled 3-DOF plant and a random-excitation, Stribeck, noisy variant; a base fed
through the inputs reaches the same skyhook ratio; a communication step of 10/fs equals ten of
1/fs; start values set by the importing tool take effect; a bad parameter is refused with the field
named; FMU state round-trips. The rig's parameter list is the C++ one, checked against the bindings
and the scenario keys."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach
from skyreach import _core
from skyreach.fmu import FmuError, export_fmu
from skyreach.scenario.schema import BY_SECTION

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402
from fmu_master import Fmu, cosimulate, per_dof, refused_at_initialization  # noqa: E402

FS = 1e4
# The rig's per-DOF outputs and the record channels they equal.
CHANNELS = {
    "gap": "measured_relative_displacement",
    "geophone": "measured_velocity",
    "measured_base_velocity": "measured_base_velocity",
    "platform_displacement": "platform_displacement",
    "platform_velocity": "platform_velocity",
    "relative_displacement": "relative_displacement",
    "base_displacement": "base_displacement",
    "base_velocity": "base_velocity",
    "target_displacement": "target_displacement",
    "target_velocity": "target_velocity",
}


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def rig_file(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export_fmu(
        "paper-10hz", tmp_path_factory.mktemp("rig") / f"rig{request.param}.fmu", fmi=request.param, what="rig"
    )


def test_the_rig_parameters_are_the_cpp_lists_of_the_scenario_keys() -> None:
    # One list per section in C++ (plant.hpp, sensors.hpp, excitation.hpp; rig_fields.hpp adds the
    # rest): each is a scenario key and a property of the bound config; the scenario's own extras are
    # the SDOF convenience keys and a record's file.
    names = _core.rig_field_names()
    assert len(names) == len(set(names))
    extras = {
        "plant": {"mass", "natural_frequency_hz", "damping_ratio"},
        "excitation": {"recorded_file", "recorded_sha256"},
    }
    configs = {"plant": _core.PlantConfig(), "sensors": _core.SensorConfig(), "excitation": _core.ExcitationConfig()}
    for section, config in configs.items():
        fields = {n.split(".", 1)[1] for n in names if n.startswith(section + ".")}
        assert fields == set(BY_SECTION[section]) - extras.get(section, set()), section
        assert all(hasattr(config, f) for f in fields), section
    rest = [n for n in names if n.split(".")[0] not in configs]
    assert rest == [
        "controller.sample_rate_hz",
        "controller.target_frequency_hz",
        "controller.target_damping",
        "simulation.integrator",
        "simulation.substeps",
        "simulation.seed",
        "simulation.duration",
    ]
    assert all(n.split(".", 1)[1] in BY_SECTION[n.split(".")[0]] for n in rest)


def test_fmpy_validation_finds_no_problem_in_the_rig(rig_file: Path) -> None:
    assert validate_fmu(str(rig_file)) == []
    md = read_model_description(str(rig_file))
    assert md.coSimulation.modelIdentifier == "skyreach_rig"
    v = {x.name: x for x in md.modelVariables}
    assert v["plant.M[0,0]"].start == "1.0" and v["plant.M[0,0]"].unit == "kg"
    assert v["plant.K[0,0]"].unit == "N/m" and float(v["plant.K[0,0]"].start) == pytest.approx((2 * np.pi * 12) ** 2)
    assert v["sensors.adc_bits"].type in ("Integer", "Int32") and v["sensors.adc_bits"].start == "16"
    assert v["excitation.kind"].type == "String" and v["excitation.kind"].start == "sine"
    assert v["simulation.integrator"].start == "exact" and v["base_input"].start == "false"
    assert v["u[0]"].causality == "input" and v["base_displacement_input[0]"].causality == "input"
    for name in CHANNELS:
        assert v[f"{name}[0]"].causality == "output", name
    assert v["applied_control[0]"].causality == "output"
    # Every rig key is a parameter (empty arrays, such as the flexible modes, have no elements).
    cfg = skyreach.load_scenario("paper-10hz").to_config()
    for key in _core.rig_field_names():
        section, _, field = key.partition(".")
        value = getattr(cfg if section == "simulation" else getattr(cfg, section), field)
        present = any(n == key or n.startswith(key + "[") for n in v)
        assert present or np.asarray(value).size == 0, key


def _pair(sc: skyreach.Scenario, fmi: int, tmp: Path, before: Any = None) -> tuple[Fmu, Fmu]:
    ctl = Fmu(export_fmu(sc, tmp / "c.fmu", fmi=fmi), tmp, "controller")
    rig = Fmu(export_fmu(sc, tmp / "r.fmu", fmi=fmi, what="rig"), tmp, "rig")
    ctl.start()
    rig.start(before)
    return ctl, rig


@pytest.mark.parametrize(
    ("scenario", "overrides"),
    [
        ("paper-10hz", {}),  # the paper's experiment, all 25 s: engaged at 5 s, adapted, on the target
        ("coupled-3dof", {"simulation.duration": 0.6, "simulation.engage_at": 0.2}),  # 3 DOF, 4 actuators
        (
            "paper-10hz",
            {
                "simulation.duration": 0.8,
                "simulation.engage_at": 0.2,
                "excitation.kind": "random",
                "plant.friction_model": "stribeck",
                "sensors.gap_noise_density": 1e-9,
                "sensors.geophone_noise_density": 3e-9,
                "sensors.delay_samples": 2,
                "simulation.seed": 7,
            },
        ),
    ],
    ids=["paper-10hz", "coupled-3dof", "random-stribeck-noisy"],
)
@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_cosimulation_reproduces_simulate_bit_for_bit(
    scenario: str, overrides: dict[str, Any], fmi: int, tmp_path: Path
) -> None:
    sc = skyreach.load_scenario(scenario, overrides)
    run = skyreach.simulate(sc)
    fs = float(sc.get_key("controller.sample_rate_hz"))
    n, r = sc.n_dof, sc.n_actuators
    ctl, rig = _pair(sc, fmi, tmp_path)
    got = cosimulate(ctl, rig, run.samples, fs, run.engage_index, n, r, list(CHANNELS))
    ctl.close()
    rig.close()
    for name, channel in CHANNELS.items():
        np.testing.assert_array_equal(got[name], run[channel], err_msg=name)
    np.testing.assert_array_equal(got["u"], run["control"])
    np.testing.assert_array_equal(got["a_hat"], run["params"])
    assert np.abs(got["u"]).max() > 0.0 and np.abs(got["platform_velocity"]).max() > 0.0
    if scenario == "paper-10hz" and not overrides:  # adapted: on the skyhook target over the last 2 s
        last = slice(-int(2 * fs), None)
        ratio = np.std(got["platform_displacement"][last]) / np.std(got["target_displacement"][last])
        assert abs(ratio - 1.0) < 0.05, ratio


@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_a_jacobi_master_adds_a_sample_of_delay_that_the_rig_can_take_back(fmi: int, tmp_path: Path) -> None:
    # A master that steps both FMUs on each other's last outputs (Jacobi, as fmpy's SSP master and
    # many tools do) gives the rig the command one sample late. A rig exported with
    # sensors.delay_samples one lower then reproduces simulate() bit for bit.
    sc = skyreach.load_scenario("paper-10hz", {"simulation.duration": 1.5, "simulation.engage_at": 0.3})
    run = skyreach.simulate(sc)
    ctl = Fmu(export_fmu(sc, tmp_path / "c.fmu", fmi=fmi), tmp_path, "controller")
    rig = Fmu(
        export_fmu(sc.with_overrides({"sensors.delay_samples": 0}), tmp_path / "r.fmu", fmi=fmi, what="rig"),
        tmp_path,
        "rig",
    )
    ctl.start()
    rig.start()
    got = cosimulate(ctl, rig, run.samples, FS, run.engage_index, 1, 1, list(CHANNELS), jacobi=True)
    ctl.close()
    rig.close()
    for name, channel in CHANNELS.items():
        np.testing.assert_array_equal(got[name], run[channel], err_msg=name)
    np.testing.assert_array_equal(got["u"], run["control"])


SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="skyreach-loop"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="loop">
    <ssd:Connectors>
      <ssd:Connector name="engage" kind="input"><ssc:Boolean/></ssd:Connector>
    </ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="controller" source="resources/controller.fmu">
        <ssd:Connectors>
          <ssd:Connector name="gap[0]" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="geophone[0]" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="engage" kind="input"><ssc:Boolean/></ssd:Connector>
          <ssd:Connector name="u[0]" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="rig" source="resources/rig.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u[0]" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="gap[0]" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="geophone[0]" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="platform_displacement[0]" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="rig" startConnector="gap[0]" endElement="controller" endConnector="gap[0]"/>
      <ssd:Connection startElement="rig" startConnector="geophone[0]"
                      endElement="controller" endConnector="geophone[0]"/>
      <ssd:Connection startElement="controller" startConnector="u[0]" endElement="rig" endConnector="u[0]"/>
      <ssd:Connection startConnector="engage" endElement="controller" endConnector="engage"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"""


def test_fmpy_ssp_master_runs_the_loop_as_simulate(tmp_path: Path) -> None:
    # fmpy's own master (fmpy.ssp.simulate_ssp: FMI 2.0, Jacobi, connections applied after each
    # step) over the two FMUs joined in an SSP, the rig exported with one sample less of delay (the
    # master's): simulate() bit for bit. Its system input reaches the controller a step late, so
    # engage is raised one step early.
    from fmpy.ssp.simulation import simulate_ssp

    sc = skyreach.load_scenario("paper-10hz", {"simulation.duration": 1.5, "simulation.engage_at": 0.3})
    run = skyreach.simulate(sc)
    ssp = tmp_path / "loop.ssp"
    with zipfile.ZipFile(ssp, "w") as z:
        z.writestr("SystemStructure.ssd", SSD)
        z.write(export_fmu(sc, tmp_path / "c.fmu"), "resources/controller.fmu")
        z.write(
            export_fmu(sc.with_overrides({"sensors.delay_samples": 0}), tmp_path / "r.fmu", what="rig"),
            "resources/rig.fmu",
        )
    k_e = run.engage_index
    out = simulate_ssp(str(ssp), stop_time=1.5, step_size=1 / FS, input={"engage": lambda t: t >= (k_e - 1.5) / FS})
    # Row k: after step k, the rig's readings at t_k+1 and the controller's u_k.
    m = min(out.shape[0], run.samples) - 1
    assert m >= run.samples - 2
    np.testing.assert_array_equal(out["rig.platform_displacement[0]"][:m], run["platform_displacement"][1 : m + 1, 0])
    np.testing.assert_array_equal(out["rig.gap[0]"][:m], run["measured_relative_displacement"][1 : m + 1, 0])
    np.testing.assert_array_equal(out["controller.u[0]"][:m], run["control"][:m, 0])
    assert np.abs(out["controller.u[0]"]).max() > 0.0


def test_a_base_fed_through_the_inputs(tmp_path: Path) -> None:
    """The base of a paper-10hz run fed to the rig's inputs at each point. Over a step the rig then
    moves the base on the line x0 + x0' t from the point (the inputs held) where simulate() moves it on
    the cubic Hermite segment between the samples; the two differ by at most max|x0''| T^2 / 2 per
    sample. The target, a linear filter of the base, must agree within that bound. The loop does not
    agree sample by sample: differences of ~1e-12 m flip readings of the 16-bit ADC (one step of the
    gap reading is 1.5e-8 m), and the adaptation then takes another path; it must reach the same
    skyhook ratio (within 1 %) once adapted."""
    sc = skyreach.load_scenario("paper-10hz")
    run = skyreach.simulate(sc)
    x0, v0 = run["base_displacement"], run["base_velocity"]

    def base_from_inputs(f: Fmu) -> None:
        f.slave.setBoolean([f.vr["base_input"]], [True])
        f.set_real(f.reals(["base_displacement_input[0]", "base_velocity_input[0]"]), [x0[0, 0], v0[0, 0]])

    ctl, rig = _pair(sc, 2, tmp_path, base_from_inputs)
    got = cosimulate(ctl, rig, run.samples, FS, run.engage_index, 1, 1, list(CHANNELS), base=(x0, v0))
    ctl.close()
    rig.close()
    # What the rig moved with (and sensed at) each point: the line from the previous point's inputs.
    moved = np.concatenate([x0[:1], x0[:-1] + v0[:-1] * (1.0 * (1.0 / FS))])
    np.testing.assert_array_equal(got["base_displacement"], moved)
    bound = np.abs(np.diff(v0[:, 0])).max() * FS / FS**2 / 2  # max|x0''| T^2 / 2
    error = np.abs(got["target_displacement"] - run["target_displacement"]).max()
    assert 0.0 < error < bound, (error, bound)
    last = slice(-int(2 * FS), None)
    ratio = np.std(got["platform_displacement"][last]) / np.std(got["target_displacement"][last])
    ref = np.std(run["platform_displacement"][last]) / np.std(run["target_displacement"][last])
    assert abs(ratio / ref - 1.0) < 0.01, (ratio, ref)


def test_a_step_of_ten_samples_equals_ten_steps_and_state_round_trips(rig_file: Path, tmp_path: Path) -> None:
    rig = Fmu(rig_file, tmp_path, "rig")
    rig.start()
    outputs = rig.reals(per_dof("platform_displacement", 1) + per_dof("gap", 1) + per_dof("geophone", 1))
    u = rig.reals(["u[0]"])
    rig.set_real(u, [0.3])
    for k in range(500):
        rig.do_step(1 / FS, k / FS)
    state = rig.state()
    rig.set_real(u, [-0.7])
    rig.do_step(10 / FS, 500 / FS)
    once = rig.get_real(outputs)
    rig.restore(state, free=False)
    rig.set_real(u, [-0.7])
    for k in range(10):
        rig.do_step(1 / FS, (500 + k) / FS)
    assert rig.get_real(outputs) == once and once[0] != 0.0
    rig.restore(state)  # the state again: the same ten samples once more
    rig.set_real(u, [-0.7])
    rig.do_step(10 / FS, 500 / FS)
    assert rig.get_real(outputs) == once
    with pytest.raises(Exception, match="DoStep"):
        rig.do_step(2.5 / FS, 510 / FS)
    rig.close()


def test_start_values_set_in_the_importing_tool_take_effect(rig_file: Path) -> None:
    # The rig alone in fmpy's own simulate_fmu, its inputs left at 0 V, with a 4 Hz base and a 2 kg
    # platform set as start values: the passive run of simulate() with the controller never engaged.
    changes = {"excitation.frequency_hz": 4.0, "plant.M[0,0]": 2.0}
    result = fmpy.simulate_fmu(
        str(rig_file),
        stop_time=0.2,
        step_size=1 / FS,
        output_interval=1 / FS,
        start_values=changes,
        output=["platform_displacement[0]", "gap[0]"],
    )
    plant = skyreach.load_scenario("paper-10hz").to_config().plant  # K and C as exported
    matrices = {"plant.M": [[2.0]], "plant.C": plant.C.tolist(), "plant.K": plant.K.tolist()}
    passive = {"simulation.duration": 0.2, "simulation.engage_at": -1.0, "excitation.frequency_hz": 4.0}
    run = skyreach.simulate("paper-10hz", {**passive, **matrices})
    n = run.samples
    np.testing.assert_array_equal(result["platform_displacement[0]"][:n], run["platform_displacement"][:, 0])
    np.testing.assert_array_equal(result["gap[0]"][:n], run["measured_relative_displacement"][:, 0])


def test_a_bad_parameter_is_refused_with_the_field_named(rig_file: Path, tmp_path: Path) -> None:
    said = refused_at_initialization(rig_file, {"plant.M[0,0]": -1.0})
    assert "plant.M: " in said, said
    said = refused_at_initialization(rig_file, {"sensors.adc_bits": 0})
    assert "sensors.adc_bits: " in said, said
    rig = Fmu(rig_file, tmp_path, "rig")
    rig.start()
    with pytest.raises(Exception, match="Set"):  # a parameter after initialization
        rig.set_real(rig.reals(["plant.M[0,0]"]), [2.0])
    rig.close()


def test_a_recorded_excitation_comes_through_the_base_inputs(tmp_path: Path) -> None:
    # The record is not in the FMU: its rig defaults to the base inputs, and refuses to run without them.
    t = np.arange(2000) / FS
    np.savez(tmp_path / "base.npz", base_displacement=(1e-6 * np.sin(2 * np.pi * 7 * t))[:, None])
    sc = skyreach.load_scenario(
        "paper-10hz", {"excitation.kind": "recorded", "excitation.recorded_file": str(tmp_path / "base.npz")}
    )
    path = export_fmu(sc, tmp_path / "r.fmu", what="rig")
    assert {v.name: v for v in read_model_description(str(path)).modelVariables}["base_input"].start == "true"
    said = refused_at_initialization(path, {"base_input": False})
    assert "excitation.kind: 'recorded' needs the record" in said, said


def test_export_of_the_rig_refuses_what_it_cannot_carry(tmp_path: Path) -> None:
    faulty = skyreach.load_scenario(
        "paper-10hz", {"faults": [{"kind": "dropout", "channel": "gap", "start": 1.0, "duration": 0.1}]}
    )
    with pytest.raises(FmuError, match=r"^faults: "):
        export_fmu(faulty, tmp_path / "x.fmu", what="rig")
    with pytest.raises(FmuError, match=r"^simulation.seed: "):
        export_fmu(skyreach.load_scenario("paper-10hz", {"simulation.seed": 2**40}), tmp_path / "x.fmu", what="rig")
    with pytest.raises(FmuError, match=r"^--out: .*no-such-dir is not a directory"):
        export_fmu("paper-10hz", tmp_path / "no-such-dir" / "x.fmu", what="rig")
    with pytest.raises(ValueError, match=r"^plant.mass: "):
        export_fmu(skyreach.load_scenario("paper-10hz", {"plant.mass": -1.0}), tmp_path / "x.fmu", what="rig")
    r = subprocess.run(
        [sys.executable, "-m", "skyreach", "fmu", "--what", "rig", "--fmi", "3", "--out", str(tmp_path / "r.fmu")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and validate_fmu(str(tmp_path / "r.fmu")) == [], r.stderr
