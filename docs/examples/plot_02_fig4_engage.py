"""
Engaging the controller (cf. Fig. 4)
====================================

The paper's experiment, ``paper-10hz``: a 12 Hz platform with Coulomb friction on a base shaken at
10 Hz. Before the controller engages at 5 s the platform moves about three times as fast as the
base; once engaged, it settles onto the ideal skyhook's response (1.2 Hz, damping ratio 0.7), which
isolates the 10 Hz motion about a hundredfold. The slow swing after the engage is the loop's
slowest mode while the estimates converge. (This picture is the README's.)
"""

import matplotlib.pyplot as plt

import skyreach

run = skyreach.simulate("paper-10hz")
t = run["t"]
fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
ax.plot(t, 1e3 * run["base_velocity"][:, 0], color="0.65", lw=0.5, label="base x0'")
ax.plot(t, 1e3 * run["platform_velocity"][:, 0], color="C0", lw=0.6, label="platform x'")
ax.plot(t, 1e3 * run["target_velocity"][:, 0], color="C3", lw=1.0, label="ideal skyhook x_s'")
ax.axvline(run.engage_time, color="k", ls="--", lw=0.8)
ax.text(run.engage_time, 1.05, "  controller engaged", va="bottom")
ax.set(xlabel="t (s)", ylabel="velocity (mm/s)", ylim=(-1.25, 1.25))
ax.set_title("paper-10hz: the platform before and after the model-reaching controller engages")
ax.legend(loc="lower right", ncols=3)
plt.show()
