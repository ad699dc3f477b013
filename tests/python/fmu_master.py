"""What the FMU tests share: an FMU driven through fmpy's FMI 2.0 or 3.0 API (the same calls for both),
and a Gauss-Seidel co-simulation master over fmpy of the controller FMU and the rig FMU."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


class Fmu:
    """An FMU through fmpy, instantiated; ``start()`` initializes it (``before`` may set parameters
    and inputs while it is initializing)."""

    def __init__(self, path: Path, tmp: Path, name: str = "fmu") -> None:
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.v3 = self.md.fmiVersion.startswith("3")
        kw = {
            "unzipDirectory": extract(str(path), str(tmp / name)),
            "modelIdentifier": self.md.coSimulation.modelIdentifier,
            "instanceName": name,
        }
        if self.v3:
            self.slave: Any = FMU3Slave(guid=self.md.guid, **kw)
        else:
            self.slave = FMU2Slave(guid=self.md.guid, **kw)
        self.slave.instantiate()
        self.set_real = self.slave.setFloat64 if self.v3 else self.slave.setReal
        self.get_real = self.slave.getFloat64 if self.v3 else self.slave.getReal
        self.get_int = self.slave.getInt32 if self.v3 else self.slave.getInteger

    def start(self, before: Callable[[Fmu], None] | None = None) -> None:
        if self.v3:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
        if before is not None:
            before(self)
        self.slave.exitInitializationMode()

    def do_step(self, h: float, t: float = 0.0) -> None:
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def reals(self, names: Sequence[str]) -> list[int]:
        return [self.vr[n] for n in names]

    def state(self) -> Any:
        return self.slave.getFMUState() if self.v3 else self.slave.getFMUstate()

    def restore(self, state: Any, free: bool = True) -> None:
        if self.v3:
            self.slave.setFMUState(state)
            if free:
                self.slave.freeFMUState(state)
        else:
            self.slave.setFMUstate(state)
            if free:
                self.slave.freeFMUstate(state)

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


def refused_at_initialization(path: Path, start_values: Mapping[str, Any]) -> str:
    """What the FMU's logger said when ``fmpy.simulate_fmu`` with these start values failed, as a user
    sees it. Run in a child process: a logger passed to fmpy in this process would stay registered in
    fmpy's FMI 2.0 logging proxy, which every later FMU message would then call freed."""
    code = (
        "import fmpy\n"
        f"fmpy.simulate_fmu({str(path)!r}, stop_time=0.01, output_interval=1e-4, start_values={dict(start_values)!r})\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0, "the FMU accepted " + repr(start_values)
    assert "ExitInitializationMode" in r.stderr, r.stderr
    return r.stdout + r.stderr


def per_dof(name: str, n: int) -> list[str]:
    return [f"{name}[{i}]" for i in range(n)]


def cosimulate(
    ctl: Fmu,
    rig: Fmu,
    samples: int,
    fs: float,
    engage_index: int,
    n: int,
    r: int,
    record: Sequence[str],
    base: tuple[np.ndarray, np.ndarray] | None = None,
    every: int = 1,
    jacobi: bool = False,
) -> dict[str, np.ndarray]:
    """The controller FMU and the rig FMU in closed loop, Gauss-Seidel with a communication step of
    ``every``/fs: at each point t_k the rig's readings (the sensors at t_k) go to the controller,
    which steps (engaged from sample ``engage_index``); its command goes to the rig, which steps to
    t_k+1. ``jacobi``: both step on what the other gave at the last point (the rig on the command of
    the previous step: one sample more of delay). ``base``: the base displacement and velocity
    (samples x n) fed to the rig's inputs at each point (its base_input must be true). Returns the
    rig's outputs ``record`` (per DOF) at each point, ``u`` and ``a_hat`` after each controller step."""
    h = every / fs
    points = samples // every
    sensors = rig.reals(per_dof("gap", n) + per_dof("geophone", n))
    ctl_in = ctl.reals(per_dof("gap", n) + per_dof("geophone", n))
    p = sum(1 for name in ctl.vr if name.startswith("a_hat["))
    ctl_out = ctl.reals(per_dof("u", r) + per_dof("a_hat", p))
    rig_u = rig.reals(per_dof("u", r))
    seen = rig.reals([x for name in record for x in per_dof(name, n)])
    base_in = rig.reals(per_dof("base_displacement_input", n) + per_dof("base_velocity_input", n))
    engage = [ctl.vr["engage"]]
    out = np.empty((points, len(seen)))
    u = np.empty((points, r))
    a = np.empty((points, p))
    engaged = False
    previous = ctl.get_real(ctl_out)[:r]  # the command before the first step (Jacobi)
    for q in range(points):
        k = q * every
        t = k / fs
        if base is not None:
            rig.set_real(base_in, [*base[0][k], *base[1][k]])
        out[q] = rig.get_real(seen)
        ctl.set_real(ctl_in, rig.get_real(sensors))
        if (k >= engage_index >= 0) != engaged:
            engaged = not engaged
            ctl.slave.setBoolean(engage, [engaged])
        ctl.do_step(h, t)
        y = ctl.get_real(ctl_out)
        u[q], a[q] = y[:r], y[r:]
        rig.set_real(rig_u, previous if jacobi else y[:r])
        previous = y[:r]
        rig.do_step(h, t)
    result = {name: out[:, j * n : (j + 1) * n] for j, name in enumerate(record)}
    result["u"], result["a_hat"] = u, a
    return result
