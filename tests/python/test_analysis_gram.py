"""The eq. (14) Gram matrix of skyreach.analysis.excitation_gram (C++, built from Regressor::dense)
against a numpy sum, and what it shows for a sine and for broadband excitation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from skyreach import analysis

RNG = np.random.default_rng(20240607)


def highpass_mass_signal(d: np.ndarray, fs: float, kbar: float, cbar: float) -> np.ndarray:
    """-kbar s/(s + cbar) d, discretised with the bilinear transform (the controller's C-bar z - K-bar d)."""
    b, a = signal.bilinear([-kbar, 0.0], [1.0, cbar], fs)
    return signal.lfilter(b, a, d)


def test_gram_matches_a_numpy_sum_and_a_sine_is_not_persistent() -> None:
    fs = 10000.0
    t = np.arange(int(12 * fs)) / fs
    omega_s, zeta_s = 2 * np.pi * 1.2, 0.7
    kbar, cbar = omega_s**2, 2 * zeta_s * omega_s
    # 10 Hz sine, as the paper's Fig. 8: the mass column is nearly -kbar times the stiffness column.
    d = 3.6e-6 * np.sin(2 * np.pi * 10.0 * t)
    dd = np.gradient(d, 1 / fs)
    m = highpass_mass_signal(d, fs, kbar, cbar)
    f = np.where(dd >= 0.0, 1.0, -1.0)  # sgn d', never 0
    g = analysis.excitation_gram(d, dd, m, f, fs, start=4.0, window=2.0)
    assert g.parameter_names == ["k", "c", "m", "f"]
    assert g.gram.shape == (4, 4, 4)  # [4, 6), [6, 8), [8, 10), [10, 12)
    np.testing.assert_array_equal(g.t_first, [4.0, 6.0, 8.0, 10.0])
    rows = slice(40000, 60000)
    Y = np.column_stack([d, dd, m, f])[rows]
    G = Y.T @ Y / fs
    np.testing.assert_allclose(g.gram[0], G, rtol=1e-12, atol=1e-12 * np.abs(G).max())
    np.testing.assert_allclose(
        g.singular_values[0], np.linalg.svd(G, compute_uv=False), rtol=1e-9, atol=1e-12 * np.abs(G).max()
    )
    cosine = np.abs(G) / np.sqrt(np.outer(np.diag(G), np.diag(G)))
    np.testing.assert_allclose(g.angle_deg[0], np.degrees(np.arccos(np.minimum(cosine, 1.0))), atol=1e-9)
    # The steady-state phase lead of s/(s + cbar) at 10 Hz is the angle between the K and M columns.
    expected = math.degrees(math.atan(cbar / (2 * np.pi * 10.0)))
    np.testing.assert_allclose(g.angle_between("k", "m"), expected, atol=0.05)
    np.testing.assert_allclose(g.gram[0][3, 3], 2.0, rtol=1e-12)  # sgn^2 over 2 s: the paper's 2.0000
    print(
        f"10 Hz sine: angle(k, m) {g.angle_between('k', 'm')[0]:.3f} deg (atan(cbar/w) = {expected:.3f}); "
        f"singular values {np.array2string(g.singular_values[0], precision=3)}"
    )
    # One frequency: d, d' and the mass signal span only {sin, cos}, so G is singular, as the paper's
    # "singular values 2.0, 8.64e-8, 7.18e-8, and 0".
    assert np.all(g.correlation_condition_number > 1e12)
    assert np.all(g.correlation_singular_values[:, -1] < 1e-12)


def test_broadband_excitation_is_persistent_but_k_and_m_stay_close() -> None:
    # d = white noise band-passed to 3-12 Hz (the band of the paper-random scenario). Every 2-s window
    # now has a regular Gram matrix. The K-M angle is not 90 deg, though: it is the one the spectra
    # predict, cos(theta) = |int S_d Re H_m| / sqrt(int S_d int S_d |H_m|^2) with H_m the (discrete)
    # high-pass and S_d = |B|^2, checked over a 90-s window, whose sampling scatter is about 0.4 deg
    # (2-s windows scatter by about 2.5 deg; sqrt(2/90) of that).
    fs = 10000.0
    rng = np.random.default_rng(4)
    omega_s, zeta_s = 2 * np.pi * 1.2, 0.7
    kbar, cbar = omega_s**2, 2 * zeta_s * omega_s
    b, a = signal.butter(2, [3.0, 12.0], btype="band", fs=fs)
    d = signal.lfilter(b, a, rng.standard_normal(int(100 * fs)))
    dd = np.gradient(d, 1 / fs)
    m = highpass_mass_signal(d, fs, kbar, cbar)
    f = np.where(dd >= 0.0, 1.0, -1.0)
    short = analysis.excitation_gram(d, dd, m, f, fs, 10.0, 2.0)
    long = analysis.excitation_gram(d, dd, m, f, fs, 10.0, 90.0)
    w = np.linspace(0.0, np.pi, 200001)
    _, hd = signal.freqz(b, a, worN=w)
    _, hm = signal.freqz(*signal.bilinear([-kbar, 0.0], [1.0, cbar], fs), worN=w)
    sd = np.abs(hd) ** 2
    cosine = abs(np.trapezoid(sd * hm.real, w)) / math.sqrt(np.trapezoid(sd, w) * np.trapezoid(sd * np.abs(hm) ** 2, w))
    predicted = math.degrees(math.acos(cosine))
    print(
        f"broadband 3-12 Hz: angle(k, m) {long.angle_between('k', 'm')[0]:.2f} deg over 90 s (predicted "
        f"{predicted:.2f}); 2-s windows: correlation condition number {short.correlation_condition_number.min():.3g}"
        f"..{short.correlation_condition_number.max():.3g}, smallest correlation singular value "
        f"{short.correlation_singular_values[:, -1].min():.3g}"
    )
    assert abs(long.angle_between("k", "m")[0] - predicted) < 1.5
    assert short.gram.shape[0] == 45
    assert np.all(short.correlation_condition_number < 1e3)


def test_gram_layouts_and_errors() -> None:
    fs, n = 1000.0, 5000
    sig = [RNG.standard_normal((n, 2)) for _ in range(4)]
    g = analysis.excitation_gram(*sig, fs, 0.0, 1.0, 2, stiffness_structure="symmetric")
    assert g.parameter_names[:3] == ["K[0,0]", "K[0,1]", "K[1,1]"]
    assert g.gram.shape == (2, 9, 9)
    d0, d1 = sig[0][:1000, 0], sig[0][:1000, 1]
    np.testing.assert_allclose(g.gram[0][1, 1], (d0 @ d0 + d1 @ d1) / fs, rtol=1e-12)
    with pytest.raises(ValueError, match=r"^count: the window \[4, 6\) s is outside the record \[0, 5\) s"):
        analysis.excitation_gram(*sig, fs, 0.0, 2.0, 3)
    with pytest.raises(ValueError, match=r"^count: must be >= 1"):
        analysis.excitation_gram(*sig, fs, 0.0, 2.0, 0)
    with pytest.raises(ValueError, match=r"^start: the first window must start inside the record"):
        analysis.excitation_gram(*sig, fs, 6.0, 2.0)
    with pytest.raises(ValueError, match=r"^mass_signal: expected shape \(5000, 2\)"):
        analysis.excitation_gram(sig[0], sig[1], sig[2][:-1], sig[3], fs, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"^friction_signal: expected shape"):
        analysis.excitation_gram(sig[0], sig[1], sig[2], None, fs, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"^mass_structure: must be 'diagonal', 'symmetric' or 'full'"):
        analysis.excitation_gram(*sig, fs, 0.0, 1.0, mass_structure="sym")
    with pytest.raises(ValueError, match=r"^b: no parameter 'x'; the parameters are K\[0,0\], "):
        g.angle_between("K[0,0]", "x")
