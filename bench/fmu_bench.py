"""One control sample through the controller FMU (fmpy, FMI 2.0 or 3.0) against a direct Controller.step call.

    python bench/fmu_bench.py [--samples N] [--repeats R] [--fmi 2|3]

Both run the same recorded sensor stream of paper-10hz (engaged from sample 3000): the FMU as an FMI
master drives it, fmi2SetReal (gap, geophone) + fmi2SetBoolean (engage) + fmi2DoStep(1/fs) +
fmi2GetReal (u) per sample; the direct path calls ``Controller.step(d, g)`` and reads ``output()``.
Prints per-sample medians and percentiles of R repeats of N samples each, and their ratio.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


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
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(path), str(tmp / "x"))
    h = 1.0 / 1e4

    def fmu_pass() -> float:
        kind = FMU3Slave if args.fmi == 3 else FMU2Slave
        fmu = kind(
            guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c"
        )
        fmu.instantiate()
        if args.fmi == 2:
            fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        set_real = fmu.setFloat64 if args.fmi == 3 else fmu.setReal
        get_real = fmu.getFloat64 if args.fmi == 3 else fmu.getReal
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
    for name, t in ((f"FMI {args.fmi}.0 doStep via fmpy", fmu_t), ("Controller.step", direct_t)):
        q = np.percentile(np.array(t) * 1e6, [50, 10, 90])
        print(
            f"{name:<22} per sample: median {q[0]:.2f} us (p10 {q[1]:.2f}, p90 {q[2]:.2f}), "
            f"{args.repeats} x {n} samples"
        )
    print(f"ratio FMU / direct (medians): {np.median(fmu_t) / np.median(direct_t):.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
