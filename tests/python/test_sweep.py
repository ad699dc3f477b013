"""Studies on Dask (issue 12): a sweep gives the numbers of the same runs done one by one; a study
killed half-way and resumed equals an uninterrupted one; a LocalCluster of 2 worker processes reached
by its address equals the local default; bad studies are refused before anything runs; failed and
diverged runs are recorded; the robustness study's stability boundary sits where the k_d loop's
delay margin puts it."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach
from skyreach import analysis
from skyreach.studies import Study, StudyError, load_study, open_results, run_seed, sweep
from skyreach.studies.metrics import METRICS, measure
from skyreach.studies.robustness import boundary_table, delay_margin_mass, phase_margin

xr = pytest.importorskip("xarray")
distributed = pytest.importorskip("dask.distributed")

# Short runs: engaged at 1 s, measured over the last 3 s of 5.
SHORT = {"simulation.duration": 5.0, "simulation.engage_at": 1.0}
SETTINGS = {"window": 3.0}
GRID = {"plant.mass": [0.8, 1.6], "sensors.delay_samples": [0, 2]}


def _same(a: Any, b: Any) -> None:
    """The datasets are identical but for the wall times."""
    xr.testing.assert_identical(a.drop_vars("wall_time"), b.drop_vars("wall_time"))


@pytest.fixture(scope="module")
def small() -> Any:
    return sweep("paper-10hz", grid=GRID, overrides=SHORT, settings=SETTINGS, seed=5, workers=2)


def test_sweep_equals_the_runs_one_by_one(small: Any) -> None:
    assert small["run_state"].values.tolist() == [[1, 1], [1, 1]]
    assert small.sizes["plant.mass"] == 2 and small.sizes["sensors.delay_samples"] == 2
    study = Study.create("paper-10hz", grid=GRID, overrides=SHORT, metrics=SETTINGS, seed=5)
    for i, (m, d) in enumerate([(0.8, 0), (0.8, 2), (1.6, 0), (1.6, 2)]):
        # The run as a user writes it, with the documented seed of run i.
        run = skyreach.simulate(
            "paper-10hz", {**SHORT, "plant.mass": m, "sensors.delay_samples": d, "simulation.seed": run_seed(5, i)}
        )
        point = small.sel({"plant.mass": m, "sensors.delay_samples": d})
        v, tv = run["platform_velocity"][:, 0], run["target_velocity"][:, 0]
        pv = analysis.phasor(v, 1e4, 10.0, 2.0, 5.0)
        pt = analysis.phasor(tv, 1e4, 10.0, 2.0, 5.0)
        # Written out here on 1-D records (the study fits all DOF at once: the sums' order differs,
        # hence 1e-12, not bit equality; the exact comparison is measure()'s below).
        assert point["ratio"].item() == pytest.approx(abs(pv / pt), rel=1e-12)
        assert point["max_abs_u"].item() == np.max(np.abs(run["control"][10000:, 0]))
        assert point["seed"].item() == run_seed(5, i)
        final = run["params"][-1]
        np.testing.assert_array_equal(
            point["estimate_error"].values, (final - run["true_params"]) / np.abs(run["true_params"])
        )
        # And every metric as measure() gives it for this run.
        ref = measure(run, study, {})
        for metric in METRICS:
            if metric.name != "wall_time":
                np.testing.assert_array_equal(point[metric.name].values, ref[metric.name], err_msg=metric.name)
    # The controller is on: 1-4 s after the engage, still adapting, the platform is within 6-13 % of the
    # skyhook here (passive: about 80 times it at 10 Hz; converged, 1.5 %: see the robustness study).
    assert np.all(np.abs(small["ratio"].values - 1.0) < 0.2)
    assert not small["diverged"].any()


def test_two_worker_processes_by_address_equal_the_default(small: Any) -> None:
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        ds = sweep(
            "paper-10hz", grid=GRID, overrides=SHORT, settings=SETTINGS, seed=5, scheduler=cluster.scheduler_address
        )
        with distributed.Client(cluster.scheduler_address) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            ds2 = sweep("paper-10hz", grid=GRID, overrides=SHORT, settings=SETTINGS, seed=5, client=client)
    _same(ds, small)
    _same(ds2, small)


STUDY_TOML = """
[study]
name = "kill-test"
scenario = "paper-10hz"
seed = 3

[set]
simulation.duration = 5.0
simulation.engage_at = 1.0

[grid]
plant.mass = [0.7, 0.9, 1.1, 1.3, 1.5, 1.7]
sensors.delay_samples = [0, 1, 2]

[metrics]
window = 3.0
# A user metric that takes 0.15 s: the study lasts seconds however fast the machine, so the kill
# lands half-way.
functions = ["slow_metric:slow_peak_u"]
"""

SLOW_METRIC = """
import time

def slow_peak_u(run):
    time.sleep(0.15)
    return float(abs(run["control"]).max())
"""


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "skyreach", *args]


def test_killed_and_resumed_equals_uninterrupted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    study_file = tmp_path / "study.toml"
    study_file.write_text(STUDY_TOML, encoding="utf-8")
    (tmp_path / "slow_metric.py").write_text(SLOW_METRIC, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    store = tmp_path / "kill.zarr"
    path = os.pathsep.join(p for p in (str(tmp_path), os.environ.get("PYTHONPATH", "")) if p)
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": path}
    # One thread and a write after every run, so that the kill lands between runs, with some done.
    log = (tmp_path / "killed.log").open("wb")
    proc = subprocess.Popen(
        _cli("sweep", str(study_file), "--out", str(store), "--workers", "1", "--write-every", "0.01", "-q"),
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    deadline = time.monotonic() + 240.0
    done = 0
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if (store / "run_state" / ".zarray").exists():
                try:
                    done = int((open_results(store)["run_state"].values != 0).sum())
                except (OSError, ValueError, KeyError):
                    done = 0  # caught between a chunk's write and its rename: look again
                if done >= 4:
                    break
            time.sleep(0.02)
        assert proc.poll() is None, (
            "the study ended before it could be killed: " + (tmp_path / "killed.log").read_text()
        )
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)
        log.close()
    killed = open_results(store)
    left = int((killed["run_state"].values == 0).sum())
    assert 0 < left < 18, f"{left} of 18 runs pending after the kill"
    # Resume: only the pending runs.
    r = subprocess.run(
        _cli("sweep", str(study_file), "--out", str(store), "--resume", "-q"),
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "18 runs done, 0 failed" in r.stdout
    resumed = open_results(store)
    assert np.all(resumed["run_state"].values == 1)
    # The same study, uninterrupted, in this process.
    from skyreach.studies import run_study

    whole = run_study(load_study(study_file), workers=2)
    a = resumed.drop_vars("wall_time")
    b = whole.drop_vars("wall_time")
    for name in b.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    # The finished runs of the killed study were kept as they were.
    kept = killed["run_state"].values == 1
    np.testing.assert_array_equal(killed["ratio"].values[kept], resumed["ratio"].values[kept])
    # A resume of another study into it is refused, naming the option.
    other = tmp_path / "other.toml"
    other.write_text(STUDY_TOML.replace("seed = 3", "seed = 4"), encoding="utf-8")
    r = subprocess.run(
        _cli("sweep", str(other), "--out", str(store), "--resume", "-q"),
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "resume: " in r.stderr and "another study" in r.stderr
    r = subprocess.run(
        _cli("sweep", str(study_file), "--out", str(store), "-q"), env=env, capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 2 and "exists" in r.stderr and "--resume" in r.stderr


def _fails_at_light_masses(run: skyreach.Run) -> float:
    if run.scenario.get_key("plant.mass") < 1.0:
        raise RuntimeError("light platform refused by this metric")
    return float(np.max(np.abs(run["control"][:, 0])))


def test_failed_and_diverged_runs_are_recorded_and_the_study_goes_on() -> None:
    ds = sweep(
        "paper-10hz",
        grid={"plant.mass": [0.5, 1.2], "sensors.delay_samples": [1, 3]},
        overrides=SHORT,
        settings=SETTINGS,
        metrics={"peak_u": _fails_at_light_masses},
        workers=2,
    )
    light = ds.sel({"plant.mass": 0.5})
    assert np.all(light["run_state"].values == 2)
    assert all("RuntimeError: light platform refused" in e for e in light["error"].values)
    heavy = ds.sel({"plant.mass": 1.2})
    assert np.all(heavy["run_state"].values == 1) and all(e == "" for e in heavy["error"].values)
    assert np.all(heavy["peak_u"].values > 0)
    # The 0.5 kg platform with 3 samples of delay diverges (see the robustness test); a diverged run
    # is a result, not a failure.
    d = sweep(
        "paper-10hz", grid={"plant.mass": [0.5]}, overrides={**SHORT, "sensors.delay_samples": 3}, settings=SETTINGS
    )
    assert d["run_state"].item() == 1 and bool(d["diverged"].item())
    assert d["saturated_fraction"].item() > 0.5 and d["ratio"].isel(dof=0).item() > 10


def test_random_study_draws_records_and_dataset_layout(tmp_path: Path) -> None:
    random = {
        "samples": 3,
        "seed": 11,
        "plant.friction": {"distribution": "uniform", "low": 0.0, "high": 0.02},
        "sensors.gap_noise_density": {"distribution": "log-uniform", "low": 1e-11, "high": 1e-9},
        "plant.damping_ratio": {"distribution": "normal", "mean": 0.03, "std": 0.002},
        "plant.friction_model": {"distribution": "choice", "values": ["coulomb", "stribeck"]},
    }
    ds = sweep(
        "paper-10hz",
        grid={"plant.mass": [1.0, 2.0]},
        random=random,
        overrides=SHORT,
        settings=SETTINGS,
        records={"every": 500, "channels": ["platform_velocity", "control"]},
        variants={"adaptive": {}, "fixed": {"fixed_gain_error": 0.2}},
        workers=2,
    )
    assert ds["ratio"].dims == ("variant", "plant.mass", "sample", "dof")
    assert ds["estimate_error"].dims == ("variant", "plant.mass", "sample", "parameter")
    assert list(ds["parameter"].values) == ["k", "c", "m", "f"]
    # The draws: the same at every grid point and variant, in range, reproducible from the seed.
    f = ds["plant.friction"].values
    assert f.shape == (3,) and np.all((f >= 0) & (f <= 0.02))
    rng = np.random.default_rng(11)
    np.testing.assert_array_equal(f, rng.uniform(0.0, 0.02, 3))
    assert set(ds["plant.friction_model"].values) <= {"coulomb", "stribeck"}
    assert np.all(ds["run_state"].values == 1)
    # Every run has its own seed, from the study seed and its index only.
    assert len(set(ds["seed"].values.ravel().tolist())) == ds["seed"].size
    # The fixed-gain variant's estimates are the true parameters + 20 %, and stay there.
    np.testing.assert_allclose(ds["estimate_error"].sel(variant="fixed").values, 0.2, rtol=1e-12)
    # Decimated records: every 500th sample, the same as the run's own decimation.
    assert ds["record_control"].dims == ("variant", "plant.mass", "sample", "time", "actuator")
    assert ds.sizes["time"] == 100 and ds["time"].values[1] == pytest.approx(0.05)
    sc = Study.create(
        "paper-10hz",
        grid={"plant.mass": [1.0, 2.0]},
        random=random,
        overrides=SHORT,
        metrics=SETTINGS,
        variants={"adaptive": {}, "fixed": {"fixed_gain_error": 0.2}},
    ).run_scenario(4)  # variant adaptive, mass 2.0, sample 1
    rec = skyreach.simulate(sc).decimated(500, ["platform_velocity"])
    # Its pictures: the metric against a random key coloured by a grid key, and box plots per grid value.
    from skyreach.studies.plot import plot_study

    fixed = {"variant": "adaptive"}
    for name, y in (("scatter.png", "plant.mass"), ("box.png", None)):
        x = "plant.friction" if y else "plant.mass"
        assert plot_study(ds, x, y, "ratio", tmp_path / name, sel=fixed).stat().st_size > 10_000
    with pytest.raises(ValueError, match=r"^--sel: fix variant"):
        plot_study(ds, "plant.friction", None, "ratio", tmp_path / "x.png")
    np.testing.assert_array_equal(
        ds["record_platform_velocity"].isel(variant=0, sample=1).sel({"plant.mass": 2.0}).values,
        rec["platform_velocity"],
    )


def test_run_to_xarray_has_the_run_dimensions() -> None:
    run = skyreach.simulate("paper-10hz", {"simulation.duration": 0.05})
    ds = run.to_xarray()
    assert ds["platform_velocity"].dims == ("time", "dof")
    assert list(ds["parameter"].values) == run.param_names


@pytest.mark.parametrize(
    ("kwargs", "key", "words"),
    [
        ({"grid": {"plant.mas": [1.0]}}, "plant.mas", "did you mean"),
        ({"grid": {"plant.mass": [1.0, -2.0]}}, "plant.mass", "plant.mass = -2.0"),
        ({"grid": {"controller.kd": [3000.0, -1.0]}}, "controller.kd", "controller.kd = -1.0"),
        ({"grid": {"plant.mass": []}}, "grid.plant.mass", "empty"),
        ({"grid": {"plant.mass": 1.0}}, "grid.plant.mass", "list of values"),
        (
            {"random": {"plant.mass": {"distribution": "gauss"}, "samples": 2}},
            "random.plant.mass.distribution",
            "log-uniform",
        ),
        (
            {"random": {"plant.mass": {"distribution": "uniform", "low": 1.0}, "samples": 2}},
            "random.plant.mass.high",
            "missing",
        ),
        ({"random": {"plant.mass": {"distribution": "uniform", "low": 1.0, "high": 2.0}}}, "random.samples", "missing"),
        (
            {"random": {"plant.mass": {"distribution": "log-uniform", "low": 0.0, "high": 2.0}, "samples": 2}},
            "random.plant.mass.low",
            "> 0",
        ),
        ({"variants": {"fixed": {"fixed_gain_error": -1.5}}}, "variants.fixed.fixed_gain_error", "> -1"),
        ({"variants": {"bad": {"controller.law": "pid"}}}, "controller.law", "model_reaching"),
        ({"settings": {"window": 30.0}}, "metrics.window", "longer than the run"),
        ({"settings": {"window": 4.5}}, "metrics.window", "before the engage"),
        ({"settings": {"windows": 3.0}}, "metrics.windows", "did you mean"),
        ({"records": {"every": 10, "channels": ["platform_speed"]}}, "records.channels", "platform_velocity"),
    ],
)
def test_bad_studies_are_refused_before_anything_runs(kwargs: dict[str, Any], key: str, words: str) -> None:
    kw = {"overrides": SHORT, "settings": SETTINGS, **kwargs}
    if "grid" not in kw and "random" not in kw:
        kw["grid"] = {"plant.mass": [1.0]}
    start = time.perf_counter()
    with pytest.raises(StudyError) as e:
        # A client that would fail if anything were submitted: the study is refused first.
        sweep("paper-10hz", client=object(), **kw)
    assert str(e.value).startswith(f"{key}:"), str(e.value)
    assert words in str(e.value)
    assert time.perf_counter() - start < 30.0


def test_study_file_errors_name_the_entry(tmp_path: Path) -> None:
    p = tmp_path / "s.toml"
    p.write_text('[study]\nscenario = "paper-10hz"\n[grids]\nplant.mass = [1.0]\n', encoding="utf-8")
    with pytest.raises(StudyError, match=r"^grids: unknown section \(did you mean 'grid'\?\)"):
        load_study(p)
    p.write_text("[study]\nscenario = 'no-such-scenario'\n[grid]\nplant.mass = [1.0]\n", encoding="utf-8")
    with pytest.raises(StudyError, match="no-such-scenario"):
        load_study(p)
    r = subprocess.run(_cli("sweep", "no-such-study"), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "built-in: robustness" in r.stderr


def test_robustness_study_is_built_in_and_checks() -> None:
    study = load_study("robustness")
    assert study.dims == ("variant", "plant.mass", "plant.friction", "sensors.delay_samples")
    assert study.size == 3 * 12 * 4 * 4
    assert min(study.grid["plant.mass"]) == 0.5 and max(study.grid["plant.mass"]) == 4.0
    assert max(study.grid["plant.friction"]) == 0.05 and list(study.grid["sensors.delay_samples"]) == [0, 1, 2, 3]
    sc = study.run_scenario(1 * 192 + 5 * 16)  # fixed_gain, mass 1.0, friction 0, delay 0
    assert sc.get_key("controller.adaptation") is False
    np.testing.assert_allclose(
        sc.get_key("controller.initial_estimates"), 1.2 * np.asarray(sc.to_config().true_params())
    )


def test_delay_margin_of_the_kd_loop() -> None:
    kd, fs = 3000.0, 1e4
    # Without the anti-aliasing filter: omega_c tau = pi / 2 with omega_c = kd / m, tau = (d + 1/2) / fs.
    for d in range(4):
        m = delay_margin_mass(kd, fs, d)
        assert kd / m * (d + 0.5) / fs == pytest.approx(math.pi / 2, rel=1e-12)
        assert phase_margin(m, kd, fs, d) == pytest.approx(0.0, abs=1e-9)
        assert phase_margin(1.1 * m, kd, fs, d) > 0 > phase_margin(0.9 * m, kd, fs, d)
    # The anti-aliasing filter's phase at the crossover moves the boundary to heavier platforms.
    with_aa = [delay_margin_mass(kd, fs, d, 3000.0, 0.7071) for d in range(4)]
    assert all(a > delay_margin_mass(kd, fs, d) for d, a in enumerate(with_aa))
    assert phase_margin(with_aa[2], kd, fs, 2, 3000.0, 0.7071) == pytest.approx(0.0, abs=1e-9)


def test_measured_stability_boundary_matches_the_delay_margin() -> None:
    """On either side of the analytic boundary (k_d loop with delay, ZOH and anti-aliasing: 0.62 kg at
    2 samples, 0.81 kg at 3), with friction and sensor noise as in paper-10hz."""
    ds = sweep(
        "paper-10hz",
        grid={"plant.mass": [0.5, 0.7, 1.0], "plant.friction": [0.004, 0.05], "sensors.delay_samples": [2, 3]},
        variants={"model_reaching": {}},
        overrides={"simulation.duration": 6.0, "simulation.engage_at": 1.0},
        settings={"window": 3.0},
        workers=2,
    )
    rows = {r["delay_samples"]: r for r in boundary_table(ds)}
    for d, (unstable, stable) in {2: (0.5, 0.7), 3: (0.7, 1.0)}.items():
        assert unstable < rows[d]["analytic_with_aa"] < stable
        point = ds.sel(variant="model_reaching", **{"sensors.delay_samples": d})
        assert point["diverged"].sel({"plant.mass": unstable}).all(), f"{unstable} kg, {d} samples"
        assert not point["diverged"].sel({"plant.mass": stable}).any(), f"{stable} kg, {d} samples"
        assert rows[d]["measured_min_stable"] == stable
    ok = ds["ratio"].sel(variant="model_reaching", **{"plant.mass": 1.0, "plant.friction": 0.004}).isel(dof=0)
    assert np.all(np.abs(ok.values - 1.0) < 0.05)


def test_the_boundary_moves_with_kd_as_the_delay_margin_says() -> None:
    """The boundary is at a crossover k_d/m, so doubling k_d doubles the lightest stable mass: with
    k_d = 6000 it is 0.86 kg at 1 sample of delay and 1.25 kg at 2 (3000: 0.43 and 0.62)."""
    ds = sweep(
        "paper-10hz",
        grid={"plant.mass": [0.7, 1.0, 1.5], "sensors.delay_samples": [1, 2]},
        overrides={"simulation.duration": 6.0, "simulation.engage_at": 1.0, "controller.kd": 6000.0},
        settings={"window": 3.0},
        workers=2,
    )
    for d, (unstable, stable) in {1: (0.7, 1.0), 2: (1.0, 1.5)}.items():
        assert unstable < delay_margin_mass(6000.0, 1e4, d, 3000.0, 0.7071) < stable
        point = ds.sel({"sensors.delay_samples": d})
        assert bool(point["diverged"].sel({"plant.mass": unstable})), f"{unstable} kg, {d} samples"
        assert not bool(point["diverged"].sel({"plant.mass": stable})), f"{stable} kg, {d} samples"
        # A limit cycle against the rails, not a slow drift: saturated most of the time.
        assert point["saturated_fraction"].sel({"plant.mass": unstable}).item() > 0.5
        assert abs(point["ratio"].sel({"plant.mass": stable}).item() - 1.0) < 0.05


def test_sweep_plot_cli(tmp_path: Path, small: Any) -> None:
    store = tmp_path / "s.zarr"
    study = Study.create("paper-10hz", grid=GRID, overrides=SHORT, metrics=SETTINGS, seed=5)
    from skyreach.studies import run_study

    run_study(study, store=store, workers=2)
    _same(open_results(store), small)
    r = subprocess.run(
        _cli(
            "sweep",
            "plot",
            str(store),
            "--x",
            "plant.mass",
            "--y",
            "sensors.delay_samples",
            "--metric",
            "ratio",
            "--out",
            str(tmp_path / "m.png"),
        ),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "m.png").stat().st_size > 10_000
    r = subprocess.run(
        _cli("sweep", "plot", str(store), "--x", "plant.mass", "--metric", "ratioo"),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "--metric" in r.stderr and "ratio" in r.stderr
    attrs = json.loads(open_results(store).attrs["study"])
    assert attrs["grid"] == {k: list(v) for k, v in GRID.items()}


def test_docs_metrics_table_is_generated_from_the_metrics_list() -> None:
    """docs/guides/studies.md draws the metrics table with the ``skyreach-metrics`` directive
    (docs/_ext/skyreach_docs.py), which renders metrics_markdown() when the site is built; the
    directive's own rows are the store's variables that are not metrics, and none of them is."""
    from skyreach.studies.metrics import METRICS, metrics_markdown

    page = (Path(__file__).resolve().parents[2] / "docs" / "guides" / "studies.md").read_text(encoding="utf-8")
    assert page.count("```{skyreach-metrics}") == 1
    extra = page.split("```{skyreach-metrics}", 1)[1].split("```", 1)[0].strip().splitlines()
    assert extra and all(line.startswith("| ") for line in extra)
    generated = {row.split(" | ", 1)[0].strip("| `") for row in metrics_markdown().splitlines()}
    assert generated == {m.name for m in METRICS}
    assert not generated & {line.split(" | ", 1)[0].strip("| `") for line in extra}
    extension = (Path(__file__).resolve().parents[2] / "docs" / "_ext" / "skyreach_docs.py").read_text(encoding="utf-8")
    assert "metrics_markdown()" in extension


def _one(run: skyreach.Run) -> float:
    return 1.0


KILLER_METRIC = """
import os

def dies_at_light_masses(run):
    if run.scenario.get_key("plant.mass") < 1.0:
        os._exit(3)  # the worker process dies with this run
    return 1.0
"""


def test_a_killed_worker_fails_its_run_and_the_study_goes_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import dask

    (tmp_path / "killer_metric.py").write_text(KILLER_METRIC, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(tmp_path), os.environ.get("PYTHONPATH", "")) if p))
    from killer_metric import dies_at_light_masses  # type: ignore[import-not-found]

    # Dask gives a task up once it has been on 1 + allowed-failures workers that died; the runs queued
    # behind it on those workers go with it (KilledWorker too). None is lost: each is done or failed.
    # The two light masses kill both first workers at once: the runs after them still find the study.
    store = tmp_path / "k.zarr"
    grid = {"plant.mass": [0.8, 0.9, 1.2, 1.6, 2.0, 2.4]}
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        with distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            kw = {"grid": grid, "overrides": SHORT, "settings": SETTINGS, "scheduler": cluster.scheduler_address}
            ds = sweep("paper-10hz", metrics={"alive": dies_at_light_masses}, store=store, **kw)
            state = ds["run_state"].values
            assert state[0] == state[1] == 2 and "KilledWorker" in str(ds["error"].values[0])
            assert set(state.tolist()) <= {1, 2}
            # Failed only as the deaths took them: not cancelled for a lost copy of the study.
            assert all("KilledWorker" in str(e) for e in ds["error"].values[state == 2])
            assert np.all(ds["alive"].values[state == 1] == 1.0)
            # --retry-failed runs them again (here with a metric that lets its worker live).
            again = sweep("paper-10hz", metrics={"alive": _one}, store=store, resume=True, retry_failed=True, **kw)
    assert again["run_state"].values.tolist() == [1] * 6
    assert all(e == "" for e in again["error"].values)
    np.testing.assert_array_equal(again["ratio"].values[state == 1], ds["ratio"].values[state == 1])
