"""One control sample through the controller FMU (fmpy, FMI 2.0 or 3.0) against a direct Controller.step call.

    python bench/fmu_bench.py [--samples N] [--repeats R] [--fmi 2|3]

Both run the same recorded sensor stream of paper-10hz (engaged from sample 3000): the FMU as an FMI
master drives it, fmi2SetReal (gap, geophone) + fmi2SetBoolean (engage) + fmi2DoStep(1/fs) +
fmi2GetReal (u) per sample; the direct path calls ``Controller.step(d, g)`` and reads ``output()``.
Prints per-sample medians and percentiles of R repeats of N samples each, and their ratio.

Then the closed loop: the controller FMU and the rig FMU co-simulated by a Gauss-Seidel master over
fmpy with a step of 1/fs (rig readings to the controller, doStep, its command to the rig, doStep: 6
FMI calls a sample), against ``skyreach.simulate`` of the same paper-10hz run, per sample.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np


def report(name: str, t: list[float], base_name: str, base: list[float], ratio: str, samples: int) -> None:
    """Per-sample medians and percentiles of both sets of repeats, and the ratio of their medians."""
    for label, times in ((name, t), (base_name, base)):
        q = np.percentile(np.array(times) * 1e6, [50, 10, 90])
        print(
            f"{label:<22} per sample: median {q[0]:.2f} us (p10 {q[1]:.2f}, p90 {q[2]:.2f}), "
            f"{len(times)} x {samples} samples"
        )
    print(f"ratio {ratio} (medians): {np.median(t) / np.median(base):.1f}x")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--fmi", type=int, default=2, choices=(2, 3))
    args = ap.parse_args()

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    import skyreach
    from skyreach.fmu import export_fmu

    n = args.samples
    run = skyreach.simulate("paper-10hz", {"simulation.duration": n / 1e4 + 0.1})
    d = np.ascontiguousarray(run["measured_relative_displacement"][:n, 0])
    g = np.ascontiguousarray(run["measured_velocity"][:n, 0])
    cfg = skyreach.load_scenario("paper-10hz").to_config().controller
    tmp = Path(tempfile.mkdtemp())
    path = export_fmu("paper-10hz", tmp / "controller.fmu", fmi=args.fmi)
    h = 1.0 / 1e4

    unzipped: dict[Path, str] = {}

    def slave(fmu_path: Path, name: str) -> tuple[Any, dict[str, int]]:
        """The FMU through fmpy, initialized, and its value references by name. Each FMU is extracted
        once: extracting again over a binary that a previous pass loaded rewrites a mapped library."""
        m = read_model_description(str(fmu_path))
        if fmu_path not in unzipped:
            unzipped[fmu_path] = extract(str(fmu_path), str(tmp / fmu_path.stem))
        kind = FMU3Slave if args.fmi == 3 else FMU2Slave
        s = kind(
            guid=m.guid,
            unzipDirectory=unzipped[fmu_path],
            modelIdentifier=m.coSimulation.modelIdentifier,
            instanceName=name,
        )
        s.instantiate()
        if args.fmi == 2:
            s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s, {v.name: v.valueReference for v in m.modelVariables}

    def reals(s: Any) -> tuple[Any, Any]:
        """Its setter and getter of Real (FMI 3.0: Float64) variables."""
        return (s.setFloat64, s.getFloat64) if args.fmi == 3 else (s.setReal, s.getReal)

    def fmu_pass() -> float:
        fmu, vr = slave(path, "c")
        set_real, get_real = reals(fmu)
        inputs, engage, out = [vr["gap[0]"], vr["geophone[0]"]], [vr["engage"]], [vr["u[0]"]]
        t0 = time.perf_counter()
        for k in range(n):
            set_real(inputs, [d[k], g[k]])
            fmu.setBoolean(engage, [k >= 3000])
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            get_real(out)
        dt = time.perf_counter() - t0
        fmu.terminate()
        fmu.freeInstance()
        return dt / n

    def direct_pass() -> float:
        ctl = skyreach.Controller(cfg)
        t0 = time.perf_counter()
        for k in range(n):
            if k == 3000:
                ctl.engage()
            ctl.step(d[k], g[k])
            _ = ctl.output  # u, read as the FMU path reads it
        return (time.perf_counter() - t0) / n

    fmu_t = [fmu_pass() for _ in range(args.repeats)]
    direct_t = [direct_pass() for _ in range(args.repeats)]
    report(f"FMI {args.fmi}.0 doStep via fmpy", fmu_t, "Controller.step", direct_t, "FMU / direct", n)

    sc = skyreach.load_scenario("paper-10hz", {"simulation.duration": n / 1e4, "simulation.engage_at": 0.3})
    rig_path = export_fmu(sc, tmp / "rig.fmu", fmi=args.fmi, what="rig")
    ctl_path = export_fmu(sc, tmp / "ctl.fmu", fmi=args.fmi)

    def cosim_pass() -> float:
        ctl, cv = slave(ctl_path, "c")
        rig, rv = slave(rig_path, "r")
        (cset, cget), (rset, rget) = reals(ctl), reals(rig)
        readings, inputs = [rv["gap[0]"], rv["geophone[0]"]], [cv["gap[0]"], cv["geophone[0]"]]
        u_out, u_in = [cv["u[0]"]], [rv["u[0]"]]
        t0 = time.perf_counter()
        for k in range(n):
            cset(inputs, rget(readings))
            if k == 3000:
                ctl.setBoolean([cv["engage"]], [True])
            ctl.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rset(u_in, cget(u_out))
            rig.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        dt = time.perf_counter() - t0
        for s in (ctl, rig):
            s.terminate()
            s.freeInstance()
        return dt / n

    def simulate_pass() -> float:
        t0 = time.perf_counter()
        skyreach.simulate(sc)
        return (time.perf_counter() - t0) / n

    cosim_t = [cosim_pass() for _ in range(args.repeats)]
    sim_t = [simulate_pass() for _ in range(args.repeats)]
    report(f"FMI {args.fmi}.0 co-simulation", cosim_t, "skyreach.simulate", sim_t, "co-simulation / simulate", n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
