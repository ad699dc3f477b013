"""What a run records and where (issue 9, items 4 and 5): decimated and subset records, float32,
records on disk, bit-for-bit reproducibility, bounded memory, parallel runs, progress and Ctrl-C.

- ``simulation.record_every = m`` records the rows k = 0, m, 2m, ... of the full record, exactly;
  ``simulation.record`` a subset of the channels; ``simulation.record_dtype = "float32"`` the
  float64 values cast (t stays float64).
- A record directory (``record_dir``) holds the same values as the in-memory record, one .npy per
  channel that numpy alone reads, and stays valid when the run is interrupted.
- The memory of a run is what it records: a long decimated run's peak RSS stays far below what its
  full record would need.
- simulate() releases the GIL: another Python thread keeps running, two runs overlap.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach
from skyreach import _core
from skyreach.cli import main
from skyreach.scenario import ScenarioError, load_scenario
from skyreach.simulation import CHANNELS, MODEL_REFERENCE_ARRAYS, RUN_ARRAYS, Run

REPO = Path(__file__).resolve().parents[2]
# A child Python imports skyreach from where this process did (the installed package in CI, the
# source tree with its built module in development).
_CHILD_ENV = {**os.environ, "PYTHONPATH": str(Path(skyreach.__file__).resolve().parents[1])}
SHORT = {"simulation.duration": 0.5, "simulation.engage_at": 0.1}
MRAC = {**SHORT, "controller.law": "model_reference", "sensors.base_sensor": "band_limited"}


@pytest.fixture(scope="module")
def full() -> dict[str, Run]:
    """Every channel of every sample, for both laws (the model-reference law adds its two)."""
    return {"model_reaching": skyreach.simulate(None, SHORT), "model_reference": skyreach.simulate(None, MRAC)}


def _law(name: str) -> dict[str, Any]:
    return SHORT if name == "model_reaching" else MRAC


# --------------------------------------------------------------------------- one list of channels


def test_the_channels_come_from_the_cpp_list() -> None:
    table_channels = _core.record_channels()
    assert [c.name for c in table_channels] == list(CHANNELS)
    assert RUN_ARRAYS == tuple(c.name for c in table_channels if not c.model_reference_only) + (
        "param_names",
        "true_params",
    )
    assert MODEL_REFERENCE_ARRAYS == ("reference_displacement", "reference_velocity")
    for c in table_channels:
        assert c.width in ("one", "dofs", "actuators", "parameters") and c.kind in ("real", "time", "bool", "code")
        assert c.description and (c.width == "one") == (c.name in ("t", "engaged", "status", "fault"))
    # The table of a run's arrays (docs/guides/output.md, before its "Records on disk") documents
    # exactly these channels, in this order, each with the shape, dtype and unit that the C++ list
    # gives it, and exactly the run's facts.
    page = (REPO / "docs" / "guides" / "output.md").read_text(encoding="utf-8")
    section = page.split("# Output arrays", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| (`[a-z_]+`(?:, `[a-z_]+`)*) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|", section, flags=re.M)
    table = {
        name.strip("`"): (shape.strip(), dtype.strip(), unit.strip())
        for names, shape, dtype, unit in rows
        for name in names.split(", ")
    }
    documented = [name for name in table if name in CHANNELS]
    assert documented == list(CHANNELS)
    shapes = {"one": "(N,)", "dofs": "(N, n)", "actuators": "(N, r)", "parameters": "(N, p)"}
    dtypes = {"time": "float64", "real": "float64 or float32", "bool": "bool", "code": "uint8"}
    for c in table_channels:
        unit = {"": "–", "1": "–"}.get(c.unit, c.unit.replace("^2", "²"))
        assert table[c.name] == (shapes[c.width], dtypes[c.kind], unit), c.name
    facts = {name: kind for name, kind, _ in _core.run_facts()}
    assert [name for name in table if name in facts] and set(facts) <= set(table)
    for name, kind in facts.items():
        assert table[name][:2] == ("()", "bool" if kind == "bool" else "int64"), name


def test_every_channel_is_recorded_by_default(full: dict[str, Run]) -> None:
    reaching, reference = full["model_reaching"], full["model_reference"]
    assert reaching.channels == [c for c in CHANNELS if c not in MODEL_REFERENCE_ARRAYS]
    assert reference.channels == list(CHANNELS)
    assert reaching.samples == reaching.rows == 5000 and reaching.record_every == 1
    assert reaching["t"].dtype == np.float64 and reaching["engaged"].dtype == bool
    assert reaching["status"].dtype == np.uint8 and reaching["platform_velocity"].shape == (5000, 1)
    assert reaching.engage_index == reaching.engage_row == 1000 and reaching.engage_time == 0.1


# --------------------------------------------------------------------------- decimated, subset, float32


@pytest.mark.parametrize("law", ["model_reaching", "model_reference"])
@pytest.mark.parametrize("every", [7, 100, 4999, 5000, 10**6])
def test_decimated_records_are_the_rows_of_the_full_record(full: dict[str, Run], law: str, every: int) -> None:
    ref = full[law]
    run = skyreach.simulate(None, {**_law(law), "simulation.record_every": every})
    assert run.channels == ref.channels
    assert run.record_every == every and run.samples == 5000 and run.rows == -(-5000 // every)
    assert run.sample_rate_hz == 1e4 and run.duration == 0.5 and run.row_rate_hz == 1e4 / every
    for name in ref.channels:
        assert np.array_equal(run[name], ref[name][::every]), name
        assert run[name].dtype == ref[name].dtype, name
    first = -(-1000 // every)  # the first row k = i m at or after the engage sample
    assert run.engage_index == 1000 and run.engage_row == (first if first < run.rows else None)
    # The run's own decimation of the full record is the same, and says so in its configuration.
    dec = ref.decimated(every)
    assert sorted(dec) == sorted(run) and dec.scenario == run.scenario
    for name in run.channels:
        assert np.array_equal(dec[name], run[name]), name


def test_a_subset_records_only_its_channels(full: dict[str, Run]) -> None:
    ref = full["model_reaching"]
    run = skyreach.simulate(None, {**SHORT, "simulation.record": ["params", "platform_velocity", "status"]})
    # t is always recorded (first), the others in record order whatever the order given.
    assert run.scenario.get_key("simulation.record") == ["t", "params", "platform_velocity", "status"]
    assert run.channels == ["t", "platform_velocity", "params", "status"]
    assert set(run) - set(CHANNELS) == set(ref) - set(CHANNELS)  # the same facts besides
    for name in run.channels:
        assert np.array_equal(run[name], ref[name]), name
    # What needs a missing channel says so, what does not still works.
    assert "estimates" in run.summary() and run.final_estimates() == ref.final_estimates()
    bare = skyreach.simulate(None, {**SHORT, "simulation.record": ["t"]})
    assert bare.channels == ["t"] and bare.final_estimates() == {} and "estimates" not in bare.summary()


@pytest.mark.parametrize("law", ["model_reaching", "model_reference"])
def test_float32_is_the_float64_record_cast(full: dict[str, Run], law: str) -> None:
    ref = full[law]
    run = skyreach.simulate(None, {**_law(law), "simulation.record_dtype": "float32"})
    for name in ref.channels:
        want = ref[name].astype(np.float32) if CHANNELS[name].kind == "real" else ref[name]
        assert run[name].dtype == want.dtype and np.array_equal(run[name], want), name
    assert run["t"].dtype == np.float64  # float32 cannot tell 1e-4 s steps apart after 30 min
    cfg = run.scenario.to_config()
    assert cfg.record_bytes(5000) == sum(run[c].nbytes for c in run.channels)


def test_decimation_subset_and_float32_together(full: dict[str, Run], tmp_path: Path) -> None:
    ref = full["model_reaching"]
    keys = {
        "simulation.record_every": 10,
        "simulation.record": ["sigma", "control"],
        "simulation.record_dtype": "float32",
    }
    run = skyreach.simulate(None, {**SHORT, **keys})
    dec = ref.decimated(10, ["sigma", "control"], "float32")
    assert run.channels == dec.channels == ["t", "sigma", "control"]
    for name in run.channels:
        assert np.array_equal(run[name], dec[name]), name
    # Saved and loaded, it is the same run; a re-run of the saved file gives it again, bit for bit.
    path = run.save(tmp_path / "small")
    back = Run.load(path)
    assert back.channels == run.channels and back.record_every == 10 and back.samples == 5000
    again = skyreach.simulate(path)
    for name in run.channels:
        assert np.array_equal(back[name], run[name]) and np.array_equal(again[name], run[name]), name
    with pytest.raises(ValueError, match=r"^record_every: expected a multiple of this run's record_every \(10\)"):
        run.decimated(15)
    with pytest.raises(ValueError, match=r"^record: this run has no 'params'"):
        run.decimated(20, ["params"])
    with pytest.raises(ValueError, match=r"^record_dtype: this run records float32"):
        run.decimated(20, record_dtype="float64")


# --------------------------------------------------------------------------- on disk


def test_a_record_dir_holds_the_in_memory_record_and_loads_with_numpy_alone(
    full: dict[str, Run], tmp_path: Path
) -> None:
    ref = full["model_reference"]
    folder = tmp_path / "a" / "rec"  # parents are created
    run = skyreach.simulate(None, MRAC, record_dir=folder)
    assert run.record_dir == folder and f"records    {folder}" in run.summary()
    assert sorted(p.name for p in folder.iterdir()) == sorted([f"{c}.npy" for c in CHANNELS] + ["run.json"])
    for name in CHANNELS:
        plain = np.load(folder / f"{name}.npy")  # numpy alone, no skyreach
        mapped = np.load(folder / f"{name}.npy", mmap_mode="r")
        assert plain.dtype == ref[name].dtype and np.array_equal(plain, ref[name]), name
        assert np.array_equal(mapped, ref[name]) and mapped.flags.c_contiguous, name
    meta = json.loads((folder / "run.json").read_text(encoding="utf-8"))
    assert meta["samples"] == meta["completed_samples"] == 5000 and meta["record_every"] == 1
    assert meta["interrupted"] is False and meta["engage_index"] == 1000
    assert meta["param_names"] == ref.param_names and meta["true_params"] == ref["true_params"].tolist()
    assert meta["config"]["controller"]["law"] == "model_reference" and meta["version"] == _core.__version__
    # skyreach reads it back (memory-mapped), and re-runs it from the directory.
    for opened in (Run.open(folder), Run.load(folder)):
        assert opened.record_dir == folder and opened.channels == ref.channels
        for name in ref.channels:
            assert np.array_equal(opened[name], ref[name]), name
    again = skyreach.simulate(folder)
    assert again.record_dir is None and np.array_equal(again["platform_velocity"], ref["platform_velocity"])
    # Decimated, subset, float32: the same on disk as in memory.
    keys = {
        "simulation.record_every": 3,
        "simulation.record": ["params", "engaged"],
        "simulation.record_dtype": "float32",
    }
    small = skyreach.simulate(None, {**MRAC, **keys}, record_dir=tmp_path / "small")
    memory = skyreach.simulate(None, {**MRAC, **keys})
    assert small.channels == memory.channels == ["t", "params", "engaged"]
    for name in memory.channels:
        assert np.array_equal(np.load(tmp_path / "small" / f"{name}.npy"), memory[name]), name


def test_the_npy_header_is_rewritten_for_the_rows_written(tmp_path: Path) -> None:
    # Every header has the same fixed size (128 bytes, room for any shape), so end() can rewrite it.
    folder = tmp_path / "rec"
    skyreach.simulate(None, {**SHORT, "simulation.record_every": 9}, record_dir=folder)
    for name in ("t", "params"):
        with open(folder / f"{name}.npy", "rb") as f:
            assert np.lib.format.read_magic(f) == (1, 0)
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            assert f.tell() == 128 and not fortran and shape[0] == 556
        assert (folder / f"{name}.npy").stat().st_size == 128 + 556 * dtype.itemsize * (4 if name == "params" else 1)


def test_an_interrupted_disk_run_leaves_valid_npy_files(tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    calls: list[tuple[int, int]] = []

    def stop(done: int, total: int) -> None:  # Ctrl-C, from inside the run
        calls.append((done, total))
        raise KeyboardInterrupt

    with pytest.raises(skyreach.RunInterrupted) as info:
        skyreach.simulate(
            None, {"simulation.duration": 2000.0, "simulation.record_every": 3}, record_dir=folder, progress=stop
        )
    part = info.value.run
    assert len(calls) == 1 and calls[0][1] == 20_000_000
    assert part.interrupted and 0 < part.samples < 20_000_000 and part.rows == -(-part.samples // 3)
    meta = json.loads((folder / "run.json").read_text(encoding="utf-8"))
    assert meta["interrupted"] is True and meta["completed_samples"] == part.samples
    for name in part.channels:
        a = np.load(folder / f"{name}.npy")  # the header says the rows written, not the 6.7e6 planned
        assert a.shape[0] == part.rows, name
    t = np.load(folder / "t.npy", mmap_mode="r")
    assert np.array_equal(t, np.arange(part.rows) * 3 * (1.0 / 1e4))
    opened = Run.open(folder)
    assert opened.interrupted and opened.samples == part.samples and opened.planned_samples == 20_000_000


def test_a_broken_record_dir_is_named(tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    skyreach.simulate(None, SHORT, record_dir=folder)
    (folder / "sigma.npy").write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(ValueError, match=rf"^{folder / 'sigma.npy'}: not a valid \.npy array"):
        Run.open(folder)
    (folder / "sigma.npy").unlink()
    with pytest.raises(ValueError, match=rf"^{folder / 'sigma.npy'}: file not found \(listed in run\.json\)"):
        Run.open(folder)
    (folder / "run.json").unlink()
    with pytest.raises(ValueError, match=rf"^{folder}: has no run\.json: not a skyreach record directory"):
        Run.open(folder)


# --------------------------------------------------------------------------- reproducibility


def test_the_exact_integrator_is_bit_for_bit_reproducible_from_the_seed(full: dict[str, Run]) -> None:
    ref = full["model_reaching"]
    assert ref.scenario.get_key("simulation.integrator") == "exact"
    again = skyreach.simulate(None, SHORT)
    for name in ref.channels:
        assert np.array_equal(again[name], ref[name]), name
    other = skyreach.simulate(None, {**SHORT, "simulation.seed": 2})
    for name in ("measured_velocity", "measured_relative_displacement", "base_displacement"):
        assert not np.array_equal(other[name], ref[name]), name  # another seed: other noise, other ambient
    np.testing.assert_allclose(other["platform_velocity"], ref["platform_velocity"], rtol=0, atol=1e-4)


def test_a_run_recorded_before_the_integrator_key_reruns_with_rk4(full: dict[str, Run], tmp_path: Path) -> None:
    ref = full["model_reaching"]
    config = json.loads(ref.config_json)
    del config["simulation"]["integrator"]
    arrays = {k: ref[k] for k in ref}
    arrays["config"] = np.array(json.dumps(config))
    np.savez(tmp_path / "old.npz", **arrays)
    assert load_scenario(tmp_path / "old.npz").get_key("simulation.integrator") == "rk4"
    # A scenario that never set it keeps the default.
    assert load_scenario({"simulation": {"duration": 1.0}}).get_key("simulation.integrator") == "exact"


# --------------------------------------------------------------------------- memory

_RSS_SCRIPT = """
import json, resource, sys
import skyreach

keys = {"simulation.record_every": 1000, "simulation.record": ["platform_velocity", "params"]}
rss = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # kB on Linux
skyreach.simulate(None, {"simulation.duration": 1.0, **keys})  # everything loaded and warmed up
before = rss()
short = skyreach.simulate(None, {"simulation.duration": 10.0, **keys})
after_short = rss()
long = skyreach.simulate(None, {"simulation.duration": float(sys.argv[1]), **keys})
after_long = rss()
full = long.scenario.with_overrides({"simulation.record_every": 1, "simulation.record": []}).to_config()
print(json.dumps({"before": before, "after_short": after_short, "after_long": after_long, "rows": long.rows,
                  "samples": long.samples, "wall": long.wall_time, "full_bytes": full.record_bytes(long.samples)}))
"""


def test_a_long_decimated_run_keeps_its_memory_bounded() -> None:
    # 1000 s of paper-10hz (1e7 control samples, ~8 s at 1.2e6 samples/s on a loaded machine) with
    # every 1000th row of two channels: 10^4 rows, 0.4 MB. Its full record would need 1.9 GB; the
    # peak RSS may grow by no more than 32 MB over the process's (60x below the full
    # record; measured: 0.3 MB), and no more than 8 MB over that of a 10 s run: nothing grows with
    # the duration.
    child = subprocess.run(
        [sys.executable, "-c", _RSS_SCRIPT, "1000"], capture_output=True, text=True, timeout=120, env=_CHILD_ENV
    )
    assert child.returncode == 0, child.stderr
    m = json.loads(child.stdout)
    assert m["samples"] == 10_000_000 and m["rows"] == 10_000
    assert m["full_bytes"] > 1.8e9
    grown, vs_short = m["after_long"] - m["before"], m["after_long"] - m["after_short"]
    assert grown < 32e6, f"peak RSS grew by {grown / 1e6:.1f} MB"
    assert vs_short < 8e6, f"peak RSS grew by {vs_short / 1e6:.1f} MB more than for a 10 s run"


# --------------------------------------------------------------------------- threads, progress, stopping


def _timed_run(overrides: dict[str, Any]) -> float:
    t0 = time.perf_counter()
    skyreach.simulate(None, overrides)
    return time.perf_counter() - t0


def test_simulate_releases_the_gil_and_two_runs_overlap() -> None:
    keys = {"simulation.record_every": 100, "simulation.record": ["platform_velocity"]}
    # A run of about 0.4 s of wall time here, whatever this machine's speed.
    probe = _timed_run({"simulation.duration": 20.0, **keys})
    run_keys = {"simulation.duration": float(np.clip(20.0 * 0.4 / probe, 10.0, 400.0)), **keys}

    # 1. A pure-Python loop in this thread keeps going while another thread simulates.
    def count_while(work: Any) -> tuple[int, float]:
        """Iterations of a pure-Python loop while work() runs in another thread, and its time."""
        running = [True]

        def target() -> None:
            work()
            running[0] = False

        worker = threading.Thread(target=target)
        n, t0 = 0, time.perf_counter()
        worker.start()
        while running[0]:
            n += 1
        busy = time.perf_counter() - t0
        worker.join()
        return n, busy

    idle, idle_time = count_while(lambda: time.sleep(0.3))
    alone_rate = idle / idle_time
    n, busy = count_while(lambda: _timed_run(run_keys))
    # With the GIL held for the run the loop could not count at all; released, it runs at nearly
    # its own speed (a fifth of it allows for a loaded machine).
    assert n > 0.2 * alone_rate * busy, f"{n} iterations in {busy:.2f} s, {alone_rate:.0f}/s alone"

    # 2. Two runs at once overlap: their progress callbacks (called from inside each C++ run, at most
    #    every 200 ms) interleave. With the GIL held for a run, the other could not start before the
    #    first ended. Runs of ~2 s each give ~10 callbacks apiece; either may start first, and a
    #    loaded VM can delay one thread's start, so up to three attempts.
    long_run = {**run_keys, "simulation.duration": 5.0 * run_keys["simulation.duration"]}

    def interleaving() -> str:
        calls: list[str] = []

        def tagged(tag: str) -> None:
            skyreach.simulate(None, long_run, progress=lambda done, total: calls.append(tag))

        threads = [threading.Thread(target=tagged, args=(tag,)) for tag in "ab"]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        return "".join(calls)

    orders = []
    for _ in range(3):
        calls = interleaving()
        orders.append(calls)
        assert set(calls) == {"a", "b"}, f"each run reports progress: {calls!r}"
        # Overlap: each run reports progress after the other's first report.
        if calls.rfind("a") > calls.find("b") and calls.rfind("b") > calls.find("a"):
            break
    else:
        pytest.fail(f"the runs did not overlap in three attempts (progress callbacks in order): {orders}")

    # 3. And take clearly less than twice one run (2 cores: ~1x), when this process gets the cores.
    def two_at_once() -> tuple[float, float]:
        threads = [threading.Thread(target=_timed_run, args=(run_keys,)) for _ in range(2)]
        t0, c0 = time.perf_counter(), time.process_time()
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        return time.perf_counter() - t0, time.process_time() - c0

    # Up to four attempts: a shared VM's neighbours (steal time) can slow one attempt; the claim is
    # about what the runs do when they get the cores, and the first attempt that shows it ends the loop.
    ratios, shares = [], []
    for _ in range(4):
        one = _timed_run(run_keys)
        two, cpu = two_at_once()
        ratios.append(two / one)
        shares.append(cpu / two)
        if two < 1.6 * one:
            break
    else:
        if max(shares) < 1.3:  # the machine never gave this process a second core (other load)
            pytest.skip(f"no second core free: {max(shares):.2f} cores used; two runs / one: {min(ratios):.2f}")
        raise AssertionError(
            f"two concurrent runs took {min(ratios):.2f}x one run's time ({max(shares):.2f} cores used)"
        )


def test_progress_is_reported_a_few_times_a_second() -> None:
    keys = {"simulation.record_every": 100, "simulation.record": ["t"]}
    probe = _timed_run({"simulation.duration": 20.0, **keys})
    duration = float(np.clip(20.0 * 1.0 / probe, 20.0, 1000.0))  # about 1 s of wall time
    calls: list[tuple[float, int, int]] = []
    t0 = time.perf_counter()
    run = skyreach.simulate(
        None,
        {"simulation.duration": duration, **keys},
        progress=lambda done, total: calls.append((time.perf_counter(), done, total)),
    )
    wall = time.perf_counter() - t0
    assert 1 <= len(calls) <= 5 * wall + 1, calls
    assert all(total == run.samples for _, _, total in calls)
    done = [d for _, d, _ in calls]
    assert done == sorted(done) and 0 < done[0] and done[-1] < run.samples
    gaps = np.diff([t0] + [c[0] for c in calls])
    assert gaps.min() >= 0.19, gaps  # at most ~5 a second

    # A callback that raises stops the run, and its error is raised.
    def broken(done: int, total: int) -> None:
        raise RuntimeError("progress failed")

    with pytest.raises(RuntimeError, match="progress failed"):
        skyreach.simulate(None, {"simulation.duration": duration, **keys}, progress=broken)
    with pytest.raises(TypeError, match=r"^progress: expected a callable"):
        skyreach.simulate(None, SHORT, progress=3)  # type: ignore[arg-type]


def test_stop_all_runs_stops_runs_in_other_threads() -> None:
    caught: list[BaseException] = []

    def worker() -> None:
        try:
            skyreach.simulate(None, {"simulation.duration": 2000.0, "simulation.record_every": 1000})
        except BaseException as e:  # noqa: BLE001 - the test inspects it
            caught.append(e)

    th = threading.Thread(target=worker)
    th.start()
    time.sleep(0.3)
    t0 = time.perf_counter()
    _core.stop_all_runs()
    th.join(timeout=10.0)
    assert not th.is_alive() and time.perf_counter() - t0 < 1.0
    assert len(caught) == 1 and isinstance(caught[0], skyreach.RunInterrupted)
    assert 0 < caught[0].run.samples < 20_000_000
    # A run started afterwards is not affected.
    assert not skyreach.simulate(None, SHORT).interrupted


def test_ctrl_c_in_the_cli_saves_the_partial_run(tmp_path: Path) -> None:
    out, folder = tmp_path / "part.npz", tmp_path / "rec"
    cmd = [
        sys.executable,
        "-m",
        "skyreach",
        "simulate",
        "--set",
        "simulation.duration=2000",
        "--set",
        "simulation.record_every=10",
        "--out",
        str(out),
        "--record-dir",
        str(folder),
    ]
    # The child as a terminal starts it: SIGINT at its default, even if this test runs in a background
    # job that ignores it (Python then installs no KeyboardInterrupt handler).
    with subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_CHILD_ENV,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    ) as child:
        try:
            assert child.stderr is not None
            first = child.stderr.readline()  # the first progress line: the run has been going for ~2 s
            assert re.fullmatch(r"simulating [\d.]+ of 2000 s \([\d.]+ %\), \d+ s elapsed, about .+ left\n", first), (
                first + child.stderr.read()
            )
            child.send_signal(signal.SIGINT)
            _, err = child.communicate(timeout=60)
        finally:
            child.kill()
    assert child.returncode == 130, err
    m = re.search(
        r"skyreach: interrupted after (\d+) of 20000000 samples \(([\d.]+) of 2000 s simulated\); "
        rf"the partial run \((\d+) rows\) is in {re.escape(str(out))}; its records are in "
        rf"{re.escape(str(folder))}",
        err,
    )
    assert m, err
    samples, rows = int(m.group(1)), int(m.group(3))
    assert 0 < samples < 20_000_000 and rows == -(-samples // 10)
    part = Run.load(out)
    assert part.interrupted and part.samples == samples and part.rows == rows and part.planned_samples == 20_000_000
    on_disk = Run.open(folder)
    assert on_disk.interrupted and on_disk.rows == rows
    for name in part.channels:
        assert np.array_equal(np.load(folder / f"{name}.npy"), part[name]), name


# --------------------------------------------------------------------------- keys


@pytest.mark.parametrize(
    ("override", "key", "says"),
    [
        ("simulation.record_every=0", "simulation.record_every", "expected a whole number of samples >= 1"),
        ("simulation.record_every=-5", "simulation.record_every", "expected a whole number of samples >= 1"),
        ("simulation.record_every=2.5", "simulation.record_every", "expected a whole number of samples >= 1"),
        ("simulation.record_every=true", "simulation.record_every", "expected a whole number of samples >= 1"),
        ("simulation.record_every=10000000000000000000", "simulation.record_every", ">= 1"),
        (
            "simulation.record=['platform_velocty']",
            "simulation.record",
            "unknown channel 'platform_velocty' (did you mean 'platform_velocity'?); valid channels are: t, ",
        ),
        ("simulation.record=['t', 't']", "simulation.record", "channel 't' is listed twice"),
        ("simulation.record=platform_velocity", "simulation.record", "expected a list of channel names"),
        ("simulation.record=[1, 2]", "simulation.record", "expected a list of channel names"),
        ("simulation.record_dtype=float16", "simulation.record_dtype", "expected one of 'float64', 'float32'"),
        ("simulation.integrator=euler", "simulation.integrator", "expected one of 'exact', 'rk4'"),
    ],
)
def test_bad_record_keys_are_refused_with_the_key_named(
    capsys: pytest.CaptureFixture[str], override: str, key: str, says: str
) -> None:
    with pytest.raises(ScenarioError, match=rf"^{re.escape(key)}: ") as info:
        load_scenario(None, [override])
    assert says in str(info.value)
    assert main(["simulate", "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"skyreach: error: {key}: ") and "\n" not in err, err


def test_the_bound_fields_check_their_values() -> None:
    cfg = _core.SimulationConfig()
    assert (cfg.integrator, cfg.record_every, cfg.record, cfg.record_dtype) == ("exact", 1, [], "float64")
    with pytest.raises(ValueError, match=r"^record_every: must be an integer in \[1, 9223372036854775807\], got 0"):
        cfg.record_every = 0
    with pytest.raises(TypeError, match=r"^record_every: expected an integer, got float"):
        cfg.record_every = 2.0  # type: ignore[assignment]
    with pytest.raises(TypeError, match=r"^record: expected a list of channel names, got str"):
        cfg.record = "t"  # type: ignore[assignment]
    with pytest.raises(ValueError, match=r"^record: unknown channel 'x'; the channels are t, .*, status, fault$"):
        cfg.record = ["t", "x"]
    with pytest.raises(ValueError, match=r"^record_dtype: must be 'float64' or 'float32', got 'float16'"):
        cfg.record_dtype = "float16"
    with pytest.raises(ValueError, match=r"^integrator: must be 'exact' or 'rk4', got 'euler'"):
        cfg.integrator = "euler"
    cfg.record, cfg.record_every, cfg.record_dtype, cfg.integrator = ("t", "sigma"), 4, "float32", "rk4"
    assert (cfg.integrator, cfg.record_every, cfg.record, cfg.record_dtype) == ("rk4", 4, ["t", "sigma"], "float32")
    assert cfg.record_rows(10) == 3 and cfg.record_bytes(10) == 3 * (8 + 4)
    # The model-reference channels exist only with that law: refused by the C++ check, key named.
    with pytest.raises(ValueError, match=r"^simulation\.record: 'reference_velocity' exists only with"):
        skyreach.simulate(None, {**SHORT, "simulation.record": ["reference_velocity"]})
