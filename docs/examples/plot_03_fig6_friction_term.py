"""
The friction term (cf. Figs. 5, 6 and 7)
========================================

Zoomed responses after the controller has converged, with the friction term sgn(d') in the
regressor of eq. (19) (paper-10hz) and without it (paper-no-friction, the paper's Fig. 5), and the
control effort of both. The pulses where the velocity crosses zero are the Coulomb friction, which
the sgn model only approximates there; modelling it still brings the platform closer to the target.
(The base moves about a hundred times faster than both, 0.3 mm/s at 10 Hz, and is left out.)
"""

import matplotlib.pyplot as plt
import numpy as np

import skyreach

runs = {
    "with friction term (Fig. 6)": skyreach.simulate("paper-10hz", {"simulation.duration": 20.0}),
    "without (Fig. 5)": skyreach.simulate("paper-no-friction", {"simulation.duration": 20.0}),
}
fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True, layout="constrained")
for ax, (label, run) in zip(axes[:2], runs.items(), strict=True):
    t = run["t"]
    zoom = (t >= 19.7) & (t < 20.0)
    err = run["platform_velocity"][:, 0] - run["target_velocity"][:, 0]
    rms = np.sqrt(np.mean(err[t >= 15] ** 2))
    ax.plot(t[zoom], 1e6 * run["platform_velocity"][zoom, 0], lw=1, label="platform")
    ax.plot(t[zoom], 1e6 * run["target_velocity"][zoom, 0], "--", lw=1, label="skyhook target")
    ax.set(ylabel="µm/s", title=f"{label}: rms(platform - target) over 15-20 s = {1e6 * rms:.2f} µm/s")
    ax.legend(fontsize=8, ncols=3, loc="lower right")
for label, run in runs.items():
    t = run["t"]
    zoom = (t >= 19.7) & (t < 20.0)
    axes[2].plot(t[zoom], run["control"][zoom, 0], lw=1, label=label)
axes[2].set(xlabel="t (s)", ylabel="u (V)", title="Fig. 7: control effort")
axes[2].legend(fontsize=8)
plt.show()
