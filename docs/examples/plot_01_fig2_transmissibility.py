"""
Skyhook against a passive mount (cf. Fig. 2)
============================================

Transmissibility from base to platform of the ideal skyhook (a damper to an inertial "sky") and of
the classical passive mount (the damper to the base), for damping ratios 0.7 and 0.1, on a
normalised 1 Hz mount. The passive mount trades its resonance against high-frequency isolation;
the skyhook does not. The last curve is what the controller reaches on paper-10hz: the 1.2 Hz
skyhook seen through the corrected 0.5 Hz geophone, on the manifold of eq. (16): its
0.77 Hz pole pair lifts it above the ideal skyhook near 1 Hz.
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy import signal

import skyreach
from skyreach import lti

f = np.logspace(-1, 2, 600)  # Hz
w = 2 * np.pi * f
omega = 2 * np.pi * 1.0  # a 1 Hz mount

fig, ax = plt.subplots(figsize=(7.5, 4), layout="constrained")
for zeta, style in ((0.7, "-"), (0.1, "--")):
    c, k = 2 * zeta * omega, omega**2
    skyhook = k / ((1j * w) ** 2 + c * (1j * w) + k)
    classical = skyreach.classical_transmissibility(omega, zeta, f)
    ax.loglog(f, np.abs(skyhook), "C0" + style, label=f"skyhook, ζ = {zeta}")
    ax.loglog(f, np.abs(classical), "C1" + style, label=f"classical, ζ = {zeta}")

# paper-10hz on its manifold: the 1.2 Hz target seen through the corrected geophone (no plant in it)
manifold = lti.manifold_transmissibility("paper-10hz")  # a continuous scipy.signal.TransferFunction
_, h = signal.freqs(manifold.num, manifold.den, worN=2 * np.pi * 1.2 * f)  # at f x 1.2 Hz
ax.loglog(f, np.abs(h), "k:", lw=1.5, label="paper-10hz on σ̂ = 0 (frequency / 1.2 Hz)")
ax.set(xlabel="frequency / mount frequency", ylabel="|x / x0|", ylim=(1e-4, 10), title="Fig. 2: transmissibility")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=8)
plt.show()
