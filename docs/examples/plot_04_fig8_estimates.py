"""
Parameter estimates (cf. Fig. 8)
================================

The estimates k̂, ĉ, m̂ and f̂ of eq. (18) under the 10 Hz base motion, from â = 0 at the engage,
against the plant's true values. k̂ and f̂ settle near them; m̂ goes negative, because a single
sine does not excite the parameters persistently (eq. 14): at 10 Hz the mass column of Y is almost
a multiple of the stiffness column, and the controller needs the force Yâ, not the parameters.
"""

import matplotlib.pyplot as plt

import skyreach

run = skyreach.simulate("paper-10hz")
t = run["t"]
fig, axes = plt.subplots(4, 1, figsize=(7, 7), sharex=True, layout="constrained")
units = {"k": "N/m", "c": "N s/m", "m": "kg", "f": "N"}  # each per N/V of actuator gain (B = 1)
for j, (ax, name) in enumerate(zip(axes, run.param_names, strict=True)):
    ax.plot(t, run["params"][:, j], lw=1, label="estimate")
    ax.axhline(run["true_params"][j], color="k", ls=":", label="true")
    ax.set_ylabel(f"{name}̂ ({units[name]})")
axes[0].legend(loc="lower right")
axes[-1].set_xlabel("t (s)")
fig.suptitle("Fig. 8: estimates under 10 Hz base excitation (engaged at 5 s)")
plt.show()
