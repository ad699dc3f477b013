"""
Random base motion (cf. Fig. 9)
===============================

paper-random: the paper's rig under band-limited random base motion. Broadband excitation reaches
the directions a single sine leaves out (eq. 14), and the platform reaches the skyhook target within
a second or two of the engage.
"""

import matplotlib.pyplot as plt
import numpy as np

import skyreach

run = skyreach.simulate("paper-random", {"simulation.duration": 12.0})
t = run["t"]
fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
ax.plot(t, 1e3 * run["base_velocity"][:, 0], ":", lw=0.6, label="base")
ax.plot(t, 1e3 * run["platform_velocity"][:, 0], lw=0.6, label="platform")
ax.plot(t, 1e3 * run["target_velocity"][:, 0], "--", lw=0.8, label="skyhook target")
ax.axvline(run.engage_time, color="k", lw=0.8)
late = t >= run.engage_time + 3
ratio = np.sqrt(np.mean(run["platform_velocity"][late, 0] ** 2) / np.mean(run["target_velocity"][late, 0] ** 2))
ax.set(
    xlabel="t (s)",
    ylabel="velocity (mm/s)",
    title=f"Fig. 9: random base motion; platform / target rms from 3 s after the engage: {ratio:.3f}",
)
ax.legend(ncols=3, loc="lower right")
plt.show()
