"""Offline analysis of recorded or simulated signals, computed in C++ (skyreach/analysis/*.hpp).

Records are numpy arrays with samples along axis 0, ``(N,)`` or ``(N, m)``; row k is the sample at
``t = k / fs``, and a window ``[t_first, t_last)`` holds the rows with ``t_first <= t < t_last``.
Bad input raises ``ValueError("<argument>: <what is wrong>")``.

- Spectra (Welch, Hann window, one-sided density; identical to ``scipy.signal.welch``, ``csd``,
  ``coherence`` with their defaults): :func:`welch`, :func:`csd`, :func:`coherence`,
  :func:`transfer_function` (H1 = Pxy / Pxx with coherence), :func:`frequency_band`.
- Persistent excitation, eq. (14): :func:`excitation_gram` (Gram matrix of the regressor over
  windows, singular values, condition numbers, column angles).
- Convergence: :func:`settling_time`, :func:`final_value`, :func:`windowed_rms`,
  :func:`rms_settling_time`.
- Tones: :func:`phasor`, :func:`tone_amplitude` (least-squares fit of a known frequency).

>>> import numpy as np
>>> from skyreach import analysis
>>> x = np.sin(2 * np.pi * 10.0 * np.arange(20000) / 1000.0)
>>> f, pxx = analysis.welch(x, 1000.0, nperseg=1000)
>>> float(f[np.argmax(pxx)])
10.0
"""

from ._core import (
    ExcitationGram,
    RmsSettling,
    Settling,
    TransferFunctionEstimate,
    WindowedRms,
    coherence,
    csd,
    excitation_gram,
    final_value,
    frequency_band,
    phasor,
    rms_settling_time,
    settling_time,
    tone_amplitude,
    transfer_function,
    welch,
    windowed_rms,
)

__all__ = [
    "ExcitationGram",
    "RmsSettling",
    "Settling",
    "TransferFunctionEstimate",
    "WindowedRms",
    "coherence",
    "csd",
    "excitation_gram",
    "final_value",
    "frequency_band",
    "phasor",
    "rms_settling_time",
    "settling_time",
    "tone_amplitude",
    "transfer_function",
    "welch",
    "windowed_rms",
]
