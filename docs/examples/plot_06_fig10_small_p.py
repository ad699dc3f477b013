"""
A smaller adaptation gain (cf. Figs. 10 and 11)
===============================================

paper-small-p divides the paper's P by ten. The platform takes longer to reach the target (the
ratio per 1-s window), and the estimates end near the same values, more slowly.
"""

import matplotlib.pyplot as plt
import numpy as np

import skyreach
from skyreach import analysis

runs = {
    "P (paper)": skyreach.simulate("paper-10hz", {"simulation.duration": 40.0}),
    "P / 10": skyreach.simulate("paper-small-p"),
}
fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(7.5, 5.5), layout="constrained")
for label, run in runs.items():
    fs = run.sample_rate_hz
    starts = np.arange(run.engage_time, run.duration - 1.0)
    ratio = [
        analysis.tone_amplitude(run["platform_velocity"][:, 0], fs, 10.0, a, a + 1)
        / analysis.tone_amplitude(run["target_velocity"][:, 0], fs, 10.0, a, a + 1)
        for a in starts
    ]
    ax0.plot(starts - run.engage_time, ratio, marker=".", label=label)
    ax1.plot(run["t"], run["params"][:, 0], label=f"k̂, {label}")
ax0.axhspan(0.95, 1.05, color="0.9", zorder=0)
ax0.set(xlabel="time after engage (s)", ylabel="platform / target", title="Fig. 10: reaching the target")
ax0.legend()
ax1.axhline(runs["P (paper)"]["true_params"][0], color="k", ls=":", label="true k")
ax1.set(xlabel="t (s)", ylabel="k̂ (N/m)", title="Fig. 11: the stiffness estimate")
ax1.legend()
plt.show()
