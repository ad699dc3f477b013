"""The ``skyreach`` command line: --set parsing, errors (one line, exit 2), the .npz it writes, and
re-running a recorded configuration bit for bit."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from contextlib import redirect_stdout
from io import StringIO
from pathlib import Path

import numpy as np
import pytest

import skyreach
from skyreach.cli import main

SHORT = ["--set", "simulation.duration=1.5", "--set", "simulation.engage_at=0.5"]
FS = 10000.0

FLOAT_ARRAYS_N_BY_DOF = (
    "base_displacement",
    "base_velocity",
    "platform_displacement",
    "platform_velocity",
    "measured_velocity",
    "corrected_velocity",
    "relative_displacement",
    "measured_relative_displacement",
    "sigma",
    "target_velocity",
)


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A 1.5 s paper-10hz run written by the CLI (in-process)."""
    path = tmp_path_factory.mktemp("cli") / "run.npz"
    buf = StringIO()
    with redirect_stdout(buf):
        code = main(["simulate", *SHORT, "--out", str(path)])
    assert code == 0
    return path, buf.getvalue()


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"skyreach {skyreach._core.__version__}"


def test_console_script_and_module_entry_points() -> None:
    # The installed console script (pyproject: skyreach = "skyreach.cli:main") and python -m skyreach.
    script = Path(sys.executable).with_name("skyreach")
    commands = [[sys.executable, "-m", "skyreach", "--version"]]
    if script.exists():
        commands.append([str(script), "--version"])
    for cmd in commands:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == f"skyreach {skyreach.__version__}"


def test_scenarios_lists_the_builtins(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "scenarios")
    assert code == 0
    names = [line.split()[0] for line in out.splitlines()]
    assert names == sorted(skyreach.builtin_scenarios())
    assert "paper-10hz" in names
    code, out, _ = run_cli(capsys, "scenarios", "--show", "paper-10hz")
    assert code == 0 and "natural_frequency_hz = 12.0" in out


def test_keys_lists_every_key(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "keys")
    assert code == 0
    for spec in skyreach.scenario.SCHEMA:
        assert f"  {spec.name} = " in out, spec.dotted


def test_print_config_applies_set(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, _ = run_cli(
        capsys,
        "simulate",
        "--set",
        "plant.mass=2.0",
        "--set",
        "controller.P=[1e13,1e9,3e7,1e2]",
        "--set",
        "excitation.kind=random",
        "--set",
        'controller.fault_output="hold_last"',
        "--print-config",
        "json",
    )
    assert code == 0
    data = json.loads(out)
    assert data["plant"]["mass"] == 2.0
    assert data["controller"]["P"] == [1e13, 1e9, 3e7, 1e2]
    assert data["excitation"]["kind"] == "random"
    assert data["controller"]["fault_output"] == "hold_last"
    code, toml_text, _ = run_cli(capsys, "simulate", "--set", "plant.mass=2.0", "--print-config", "toml")
    path = tmp_path / "resolved.toml"
    path.write_text(toml_text)
    assert skyreach.load_scenario(path) == skyreach.load_scenario(None, {"plant.mass": 2.0})


def test_npz_contents_dtypes_and_shapes(short_run: tuple[Path, str]) -> None:
    path, _ = short_run
    with np.load(path, allow_pickle=False) as z:
        files = set(z.files)
        required = {
            "t",
            "base_displacement",
            "base_velocity",
            "platform_velocity",
            "measured_velocity",
            "relative_displacement",
            "sigma",
            "control",
            "params",
            "param_names",
            "true_params",
            "target_velocity",
            "engaged",
            "config",
            "scenario",
        }
        assert required <= files, required - files
        assert set(skyreach.simulation.RUN_ARRAYS) <= files
        N = int(round(1.5 * FS))
        assert z["t"].shape == (N,) and z["t"].dtype == np.float64
        np.testing.assert_allclose(z["t"], np.arange(N) / FS, rtol=0, atol=1e-12)
        for name in FLOAT_ARRAYS_N_BY_DOF:
            assert z[name].shape == (N, 1), name
            assert z[name].dtype == np.float64, name
            assert np.all(np.isfinite(z[name])), name
        assert z["control"].shape == (N, 1) and z["control"].dtype == np.float64
        assert z["params"].shape == (N, 4) and z["params"].dtype == np.float64
        assert list(z["param_names"]) == ["k", "c", "m", "f"] and z["param_names"].dtype.kind == "U"
        assert z["true_params"].shape == (4,) and z["true_params"].dtype == np.float64
        assert z["engaged"].shape == (N,) and z["engaged"].dtype == np.bool_
        assert z["status"].shape == (N,) and z["status"].dtype == np.uint8
        assert z["engage_index"].shape == () and int(z["engage_index"]) == int(0.5 * FS)
        for name in ("version", "wall_time"):
            assert z[name].shape == (), name
        assert str(z["version"]) == skyreach.__version__ and float(z["wall_time"]) > 0
        # engaged from t = 0.5 s on
        engaged = z["engaged"]
        assert not engaged[: int(0.5 * FS)].any() and engaged[int(0.5 * FS) :].all()
        assert z["scenario"].shape == () and str(z["scenario"]) == "paper-10hz"
        config = json.loads(str(z["config"]))
        assert config["simulation"]["duration"] == 1.5 and config["simulation"]["engage_at"] == 0.5
        assert config["plant"]["natural_frequency_hz"] == 12.0
        # true params of the SDOF plant: k = m (2 pi f)^2, c = 2 zeta sqrt(k m), m, f
        k = (2 * np.pi * 12.0) ** 2
        np.testing.assert_allclose(
            z["true_params"],
            [k, 2 * config["plant"]["damping_ratio"] * np.sqrt(k), 1.0, config["plant"]["friction"]],
            rtol=1e-12,
        )


def test_summary(short_run: tuple[Path, str]) -> None:
    path, out = short_run
    assert out.splitlines()[0].split() == ["scenario", "paper-10hz"]
    assert "simulated  1.5 s: 15000 samples at 10000 Hz, 1 DOF, 1 actuator, engaged at 0.5 s" in out
    wall = re.search(r"wall time  ([0-9.]+) s \(([0-9.]+)x real time\)", out)
    assert wall is not None, out
    # The two printed figures agree within their rounding: the wall time to 0.5 ms (a 9 ms run's
    # ratio can then be 5 % off the printed one), the ratio to 0.05.
    shown, ratio = float(wall.group(1)), float(wall.group(2))
    assert 1.5 / (shown + 5e-4) - 0.05 <= ratio, out
    assert shown <= 5e-4 or ratio <= 1.5 / (shown - 5e-4) + 0.05, out
    assert f"written    {path}" in out
    with np.load(path) as z:
        final, true, names = z["params"][-1], z["true_params"], list(z["param_names"])
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith("           ")}
    assert list(rows) == names == ["k", "c", "m", "f"]
    for name, est, tru in zip(names, final, true, strict=True):
        assert rows[name][1:3] == [f"{est:.5g}", f"{tru:.5g}"], rows[name]


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["simulate", "--set", "plant.mas=2.0"], "plant.mas: unknown key (did you mean 'plant.mass'?)"),
        (["simulate", "--set", "plant.mass=abc def"], "plant.mass: cannot parse"),
        (["simulate", "--set", 'plant.mass="abc"'], "plant.mass: expected a number"),
        (["simulate", "--set", "controller.kd=-1", "--set", "simulation.duration=0.1"], "controller.kd: "),
        (["simulate", "--set", "controller.geophone_correction=false", "--set", "simulation.duration=0.1"], "eq. (17)"),
        (["simulate", "--scenario", "no-such-scenario"], "unknown scenario 'no-such-scenario'"),
        (["simulate", "--scenario", "missing/file.toml"], "not found"),
        (["plot", "missing.npz"], "missing.npz"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str], match: str) -> None:
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("skyreach: error: ")
    assert match in lines[0]
    assert "Traceback" not in err


def test_bad_input_from_the_console(tmp_path: Path) -> None:
    # The real process: exit status 2, one line on stderr, no traceback.
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller]\nkd = 3000.0\nPP = 1.0\n")
    proc = subprocess.run(
        [sys.executable, "-m", "skyreach", "simulate", "--scenario", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.startswith("skyreach: error: controller.PP: unknown key")
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    proc = subprocess.run(
        [sys.executable, "-m", "skyreach", "simulate", "--bogus"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2 and "unrecognized arguments: --bogus" in proc.stderr


def _numeric(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files if k != "wall_time"}


def test_recorded_config_reproduces_the_run_bit_for_bit(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # Random excitation and sensor noise, so the seed matters.
    first, again, from_json, other_seed = (tmp_path / n for n in ("a.npz", "b.npz", "c.npz", "d.npz"))
    sets = [
        "--set",
        "simulation.duration=1.0",
        "--set",
        "simulation.engage_at=0.3",
        "--set",
        "simulation.seed=42",
        "--set",
        "excitation.kind=random",
        "--set",
        "sensors.geophone_noise_density=1e-8",
        "--set",
        "sensors.gap_noise_density=1e-10",
    ]
    assert run_cli(capsys, "simulate", *sets, "--out", str(first))[0] == 0
    # re-run from the .npz itself, and from its config written out as a .json file
    assert run_cli(capsys, "simulate", "--scenario", str(first), "--out", str(again))[0] == 0
    config_path = tmp_path / "config.json"
    config_path.write_text(str(np.load(first)["config"]))
    assert run_cli(capsys, "simulate", "--scenario", str(config_path), "--out", str(from_json), "-q")[0] == 0
    assert (
        run_cli(capsys, "simulate", "--scenario", str(first), "--set", "simulation.seed=43", "--out", str(other_seed))[
            0
        ]
        == 0
    )
    a, b, c, d = (_numeric(p) for p in (first, again, from_json, other_seed))
    assert a.keys() == b.keys() == c.keys()
    for name in a:
        assert a[name].dtype == b[name].dtype, name
        assert np.array_equal(a[name], b[name]), name
        assert np.array_equal(a[name], c[name]), name
    assert str(b["scenario"]) == "paper-10hz"
    # a different seed does change the run (the comparison above can fail)
    assert not np.array_equal(a["base_displacement"], d["base_displacement"])
    assert not np.array_equal(a["platform_velocity"], d["platform_velocity"])


def test_run_load_and_plot(short_run: tuple[Path, str], capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path, _ = short_run
    run = skyreach.Run.load(path)
    assert run.scenario_name == "paper-10hz"
    assert run.samples == 15000 and run.n_dof == 1
    assert run.scenario["simulation"]["duration"] == 1.5
    assert run.engage_index == 5000
    png = tmp_path / "run.png"
    code, out, _ = run_cli(capsys, "plot", str(path), "--out", str(png))
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
