"""
Engaging the controller (cf. Fig. 4)
====================================

The paper's experiment, ``paper-10hz``: a 12 Hz platform with Coulomb friction on a base shaken at
10 Hz. Before the controller engages at 5 s the platform moves about three times as fast as the
base; after it engages, the platform follows the ideal skyhook (1.2 Hz, damping ratio 0.7).
"""

import matplotlib.pyplot as plt

import skyreach

run = skyreach.simulate("paper-10hz", {"simulation.duration": 10.0})
t = run["t"]
fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
ax.plot(t, 1e3 * run["platform_velocity"][:, 0], lw=0.6, label="platform x'")
ax.plot(t, 1e3 * run["target_velocity"][:, 0], lw=0.8, label="ideal skyhook x_s'")
ax.plot(t, 1e3 * run["base_velocity"][:, 0], lw=0.6, alpha=0.6, label="base x0'")
ax.axvline(run.engage_time, color="k", ls="--", lw=0.8)
ax.text(run.engage_time, ax.get_ylim()[1] * 0.9, "  engage", va="top")
ax.set(xlabel="t (s)", ylabel="velocity (mm/s)", title="paper-10hz: platform, target and base velocity")
ax.legend(loc="lower right", ncols=3)
plt.show()
