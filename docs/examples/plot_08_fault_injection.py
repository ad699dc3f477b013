"""
Injected sensor faults and the safe output
==========================================

The built-in fault-injection scenario (the robust preset with every sensor-fault detector on),
shortened to its first two faults: a 50 µm spike on the gap reading at 20 s and a stuck geophone
at 35 s. The controller is never told; it sees only the readings, detects each fault, holds the
safe output and its estimates, and recovers.
"""

import matplotlib.pyplot as plt
import numpy as np

import skyreach

FIRST_TWO = [
    {"kind": "spike", "channel": "gap", "start": 20.0, "value": 5e-5},
    {"kind": "stuck", "channel": "geophone", "start": 35.0, "duration": 0.05},
]
run = skyreach.simulate(
    "fault-injection", {"simulation.duration": 50.0, "simulation.record_every": 10, "faults": FIRST_TWO}
)
t = run["t"]
status = run["status"]
fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True, layout="constrained")
axes[0].plot(t, 1e3 * run["platform_velocity"][:, 0], lw=0.5, label="platform")
axes[0].plot(t, 1e3 * run["target_velocity"][:, 0], lw=0.5, label="skyhook target")
axes[0].set_ylabel("mm/s")
axes[0].legend(loc="upper right", fontsize=8)
axes[1].plot(t, run["control"][:, 0], lw=0.5)
axes[1].set_ylabel("u (V)")
names = {int(s): name.lower() for name, s in skyreach.StepStatus.__members__.items()}
shown = sorted(set(np.unique(status)) - {0})
for code in shown:
    hit = status == code
    axes[2].plot(t[hit], np.full(hit.sum(), code), "|", ms=8, label=names[int(code)])
axes[2].plot(t, np.where(run["fault"] > 0, -1, np.nan), "k-", lw=4, label="fault injected")
axes[2].set(xlabel="t (s)", ylabel="status", yticks=[-1, *shown])
axes[2].legend(loc="upper left", fontsize=7, ncols=3)
fig.suptitle("fault-injection: detected faults, safe output, recovery (every 10th sample)")
plt.show()
