"""Telemetry from another Python thread while a controller runs (skyreach.Telemetry, bind_telemetry.cpp;
the channel is cpp/include/skyreach/telemetry.hpp).

process(..., telemetry=t) publishes after every step with the GIL released, so a reader thread really
runs during the C++ loop. Nothing here asserts timing: the reader must see at least some frames from
the middle of a process() call, every frame consistent and in order, and the last one equal to the
controller's state."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from skyreach import _core

FS = 10000.0
CHUNK = 100_000  # 100 periods of 10 Hz: chunk after chunk is one continuous signal


def stream(n: int, dofs: int = 1, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / FS
    rng = np.random.default_rng(seed)
    w = 2.0 * np.pi * 10.0
    d = -5e-6 * np.sin(w * t)[:, None] + 2e-8 * rng.standard_normal((n, dofs))
    g = 4e-6 * np.cos(w * t)[:, None] + 3e-8 * rng.standard_normal((n, dofs))
    return d, g


def inconsistency(frame: dict) -> str | None:
    c = frame["counters"]
    if frame["sample_index"] != c["steps"]:
        return "sample_index != counters.steps"
    if sum(c["samples"].values()) != c["steps"]:
        return "per-status counts do not add up"
    if any(c["episodes"][k] > c["samples"][k] for k in c["samples"]):
        return "more episodes than samples"
    if not all(np.isfinite(frame[k]).all() for k in ("estimates", "sigma", "output")):
        return "a value is not finite"
    return None


def assert_frame_is(frame: dict, ctl) -> None:
    assert frame["sample_index"] == ctl.counters["steps"]
    assert frame["counters"] == ctl.counters
    assert frame["status"] == ctl.status
    assert frame["engaged"] == ctl.engaged
    np.testing.assert_array_equal(frame["estimates"], ctl.estimates)
    np.testing.assert_array_equal(frame["sigma"], ctl.sigma)
    np.testing.assert_array_equal(frame["output"], ctl.output)


def test_a_reader_thread_sees_frames_while_process_runs() -> None:
    ctl = _core.Controller(_core.ControllerConfig.paper(1))
    tel = _core.Telemetry(ctl)
    assert tel.read() is None
    assert (tel.dofs, tel.actuators, tel.parameters) == (1, 1, 4)
    d, g = stream(CHUNK)
    seen: list[tuple[int, int]] = []
    bad: list[str] = []
    stop = threading.Event()

    def reader() -> None:
        while not stop.is_set():
            f = tel.read()
            if f is None:
                continue
            why = inconsistency(f)
            if why:
                bad.append(why)
            seen.append((f["sample_index"], f["publication"]))

    th = threading.Thread(target=reader)
    th.start()
    done = 0
    try:
        # Chunk after chunk until the reader has caught a few frames in the middle of one (a frame read
        # between two process() calls has a sample index that is a multiple of CHUNK).
        for i in range(60):
            ctl.process(d, g, engage_at=1000 if i == 0 else -1, telemetry=tel)
            done += CHUNK
            if i >= 1 and sum(1 for k, _ in seen if k % CHUNK) >= 5:
                break
    finally:
        stop.set()
        th.join()
    mid_run = [k for k, _ in seen if k % CHUNK]
    assert mid_run, f"the reader read {len(seen)} frames, none during a process() call"
    assert not bad, bad[:3]
    indices = [k for k, _ in seen]
    publications = [p for _, p in seen]
    assert indices == sorted(indices)
    assert publications == sorted(publications)
    # One publish per step, from the first: publication n is the frame after step n.
    assert all(k == p for k, p in seen)
    final = tel.read()
    assert final is not None
    assert final["sample_index"] == done == tel.publications
    assert final["engaged"]
    assert_frame_is(final, ctl)


def test_publish_from_python_and_the_model_reference_controller() -> None:
    ctl = _core.Controller(_core.ControllerConfig.paper(1))
    tel = _core.Telemetry(ctl)
    ctl.engage()
    for k in range(50):
        ctl.step(1e-6 * np.sin(0.1 * k), 1e-6 * np.cos(0.1 * k))
    tel.publish(ctl)
    f = tel.read()
    assert f is not None and f["publication"] == 1 and f["retries"] == 0
    assert_frame_is(f, ctl)

    mr = _core.ModelReferenceController(_core.ModelReferenceConfig.paper(1))
    mtel = _core.Telemetry(mr)
    d, g = stream(5000)
    mr.process(d, g, g, engage_at=1000, telemetry=mtel)
    f = mtel.read()
    assert f is not None and f["sample_index"] == 5000
    assert_frame_is(f, mr)
    assert f["sigma"][0] != 0.0  # the composite error s


def test_sizes_are_checked_when_the_telemetry_meets_its_controller() -> None:
    one = _core.Controller(_core.ControllerConfig.paper(1))
    three = _core.Controller(_core.ControllerConfig.paper(3))
    tel = _core.Telemetry(one)
    d, g = stream(100, dofs=3)
    with pytest.raises(ValueError, match=r"^telemetry: made for 1 DOF, 1 actuators and 4 parameters, but this"):
        three.process(d, g, telemetry=tel)
    with pytest.raises(ValueError, match=r"^telemetry: made for 1 DOF"):
        tel.publish(three)
    assert tel.read() is None  # nothing was published
    with pytest.raises(TypeError, match="^controller: expected a Controller or ModelReferenceController"):
        _core.Telemetry(object())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^timeout: must be >= 0"):
        tel.read(timeout=-1.0)
    assert _core.Telemetry.capacity == 4096  # a-hat + sigma-hat + u; more: refused (tests/cpp/test_telemetry.cpp)


def test_one_writer_at_a_time() -> None:
    a = _core.Controller(_core.ControllerConfig.paper(1))
    b = _core.Controller(_core.ControllerConfig.paper(1))
    tel = _core.Telemetry(a)
    d, g = stream(CHUNK)
    stop = threading.Event()

    def run() -> None:
        while not stop.is_set():
            a.process(d, g, telemetry=tel)

    th = threading.Thread(target=run)
    th.start()
    refused = None
    deadline = time.monotonic() + 10.0
    try:
        while time.monotonic() < deadline:  # a publish() between two process() calls is allowed
            try:
                tel.publish(b)
            except ValueError as err:
                refused = str(err)
                break
    finally:
        stop.set()
        th.join()
    assert refused is not None and refused.startswith("telemetry: another process() or publish() is writing")
