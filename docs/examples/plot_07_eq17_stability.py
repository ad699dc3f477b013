"""
The geophone condition, eq. (17)
================================

On the manifold σ̂ = 0 with a geophone of corner ω_g and damping ζ_g, the platform is stable iff
ω_s/ω_g > ζ_s/ζ_g + ζ_g/ζ_s (Routh–Hurwitz on the manifold's characteristic polynomial). The map
shades the stable region for a 1.2 Hz target against the geophone's corner and the target's damping
(ζ_g = 0.7), checked by skyreach's own ``geophone_stability`` at every point; the raw 5 Hz
geophone is far outside it, the corrected 0.5 Hz one just inside.
"""

import math

import matplotlib.pyplot as plt
import numpy as np

import skyreach

f_s, zeta_g = 1.2, 0.7
corners = np.linspace(0.05, 1.5, 120)  # geophone corner, Hz
dampings = np.linspace(0.1, 1.5, 100)  # target damping ratio


def is_stable(zeta_s: float, f_g: float) -> bool:
    target = skyreach.SkyhookTarget(2 * math.pi * f_s, zeta_s)
    return bool(skyreach.geophone_stability(target, 2 * math.pi * f_g, zeta_g).stable)


stable = np.array([[is_stable(z, fg) for fg in corners] for z in dampings])
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.contourf(corners, dampings, stable.astype(float), levels=[-0.5, 0.5, 1.5], colors=["#f4c7c3", "#c6e5c6"])
bound = [f_s / (z / zeta_g + zeta_g / z) for z in dampings]
ax.plot(bound, dampings, "k", lw=1.2, label="ω_s/ω_g = ζ_s/ζ_g + ζ_g/ζ_s")
ax.plot(0.5, 0.7, "o", color="C2", label="corrected geophone, 0.5 Hz (paper)")
ax.annotate("raw 5 Hz geophone: ratio 0.24", xy=(1.5, 0.7), xytext=(0.9, 1.3), arrowprops={"arrowstyle": "->"})
ax.set(xlabel="geophone corner (Hz)", ylabel="target damping ζ_s", title="eq. (17) for a 1.2 Hz target, ζ_g = 0.7")
ax.legend(loc="lower left", fontsize=8)
plt.show()
