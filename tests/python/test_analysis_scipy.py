"""skyreach.analysis against scipy and numpy: Welch PSD, CSD and coherence to 1e-10, H1 of
lfilter'd noise against freqz, the eq. (14) Gram matrix against a numpy sum, settling and rms
against direct numpy definitions, argument errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from skyreach import analysis

RNG = np.random.default_rng(20240607)

# Every bin within 1e-10 relative of scipy, or, for a bin far below its column's peak, within 1e-10 of
# that peak. The FFTs differ (ours: radix-2 / Bluestein; scipy: pocketfft) and so does the arithmetic
# of detrending; both round-off floors are absolute: a few ulps of the largest bin (the FFT) or of the
# removed trend (detrend 'linear' of a record whose trend is 1e4 times its fluctuation, as below),
# so a bin 1e-6 below the peak can only be compared to about 1e-10 of the peak.
RTOL = 1e-10


def close(a: np.ndarray, b: np.ndarray, rtol: float = RTOL) -> None:
    peak = np.max(np.abs(b), axis=0)
    assert a.shape == b.shape
    ok = np.abs(a - b) <= np.maximum(rtol * np.abs(b), rtol * peak)
    assert ok.all(), f"{np.count_nonzero(~ok)} bins differ; worst |diff|/peak {np.max(np.abs(a - b) / peak):.3g}"


@pytest.mark.parametrize(
    "n,nperseg,noverlap,nfft,detrend",
    [
        (10000, 256, None, None, "constant"),
        (10000, 1000, None, None, "constant"),     # not a power of two: Bluestein
        (9999, 777, 100, None, "linear"),           # odd length, odd nperseg
        (5000, 500, 0, 1024, "constant"),           # zero-padded
        (2000, 500, 499, 999, "none"),              # maximal overlap, odd nfft (no Nyquist bin)
    ],
)
def test_welch_matches_scipy(n: int, nperseg: int, noverlap: int | None, nfft: int | None, detrend: str) -> None:
    fs = 1234.5
    x = RNG.standard_normal((n, 3)) * [1.0, 1e-3, 50.0] + [0.0, 2.0, -7.0] + np.arange(n)[:, None] * 1e-3
    f, p = analysis.welch(x, fs, nperseg, noverlap, nfft, detrend)
    fr, pr = signal.welch(x, fs, nperseg=nperseg, noverlap=noverlap, nfft=nfft,
                          detrend=False if detrend == "none" else detrend, axis=0)
    close(f, fr, 1e-15)
    assert p.shape == pr.shape == (len(fr), 3)
    close(p, pr)
    f1, p1 = analysis.welch(x[:, 2], fs, nperseg, noverlap, nfft, detrend)  # 1-D in, 1-D out
    assert p1.shape == (len(fr),)
    close(p1, pr[:, 2])


@pytest.mark.parametrize("nperseg,detrend", [(512, "constant"), (1000, "linear"), (333, "none")])
def test_csd_and_coherence_match_scipy(nperseg: int, detrend: str) -> None:
    fs = 2000.0
    n = 20000
    x = RNG.standard_normal(n)
    y = np.column_stack([signal.lfilter([0.2, 0.5, 0.1], [1.0, -0.6], x) + 0.3 * RNG.standard_normal(n),
                         np.roll(x, 7) + RNG.standard_normal(n)])
    sd = False if detrend == "none" else detrend
    f, pxy = analysis.csd(x, y, fs, nperseg, detrend=detrend)
    fc, cxy = analysis.coherence(x, y, fs, nperseg, detrend=detrend)
    for j in range(2):
        fr, pr = signal.csd(x, y[:, j], fs, nperseg=nperseg, detrend=sd)
        _, cr = signal.coherence(x, y[:, j], fs, nperseg=nperseg, detrend=sd)
        close(f, fr, 1e-15)
        close(pxy[:, j], pr)
        close(cxy[:, j], cr)
    assert pxy.dtype == np.complex128 and pxy.shape == (nperseg // 2 + 1, 2)
    # Paired columns: x (N, 2) with y (N, 2) pairs column j with column j.
    xx = np.column_stack([x, RNG.standard_normal(n)])
    _, pp = analysis.csd(xx, y, fs, nperseg, detrend=detrend)
    close(pp[:, 1], signal.csd(xx[:, 1], y[:, 1], fs, nperseg=nperseg, detrend=sd)[1])


def test_transfer_function_is_csd_over_psd() -> None:
    fs, n, nperseg = 1000.0, 30000, 1024
    x = RNG.standard_normal(n)
    y = signal.lfilter([1.0, -0.3], [1.0, -0.5, 0.2], x) + 0.1 * RNG.standard_normal(n)
    est = analysis.transfer_function(x, y, fs, nperseg)
    _, pxx = signal.welch(x, fs, nperseg=nperseg)
    _, pyy = signal.welch(y, fs, nperseg=nperseg)
    _, pxy = signal.csd(x, y, fs, nperseg=nperseg)
    close(est.input_psd, pxx)
    close(est.output_psd, pyy)
    close(est.cross_psd, pxy)
    close(est.response, pxy / pxx)
    close(est.coherence, np.abs(pxy) ** 2 / (pxx * pyy))
    assert est.segments == (n - nperseg // 2) // (nperseg // 2)


def test_h1_of_filtered_noise_recovers_freqz() -> None:
    # White noise through a 4th-order Butterworth low-pass at 50 Hz (fs 1 kHz), no output noise. Two
    # effects separate H1 from freqz, both from the impulse response h (group delay up to ~13 samples)
    # reaching across segment edges:
    # - a bias: for white x, E[conj(X) Y] / E[|X|^2] is exactly the response of h[d] r(d), with r the
    #   Hann window's normalised autocorrelation (r(d) = sum_n w_n w_n+d / sum_n w_n^2); it is ~1e-3;
    # - a random error: the edges decorrelate x and y a little (coherence ~0.97 in the transition
    #   band), and H1 scatters with relative standard error sqrt((1 - C) / (C n_d)) per bin (Bendat &
    #   Piersol), n_d = S / 1.056 independent averages for 50%-overlapped Hann segments.
    # So the error, scaled by its standard error, must have an rms near 1 (0.88-1.16 over seeds and
    # segment lengths; a wrong scale, sign or conjugation would give tens to thousands).
    fs, nperseg = 1000.0, 1024
    b, a = signal.butter(4, 50.0, fs=fs)
    x = np.random.default_rng(1).standard_normal(400000)
    y = signal.lfilter(b, a, x)
    est = analysis.transfer_function(x, y, fs, nperseg)
    _, h_true = signal.freqz(b, a, worN=est.frequencies, fs=fs)
    w = signal.get_window("hann", nperseg)
    r = np.correlate(w, w, "full")[nperseg - 1:] / np.sum(w * w)
    h = signal.lfilter(b, a, np.eye(1, nperseg)[0])  # impulse response, nperseg samples
    _, h_expected = signal.freqz(h * r, [1.0], worN=est.frequencies, fs=fs)
    keep = np.abs(h_true) >= 0.1  # passband and transition band
    c = est.coherence[keep]
    standard_error = np.sqrt((1.0 - c) / (c * est.segments / 1.056))
    z = np.abs(est.response[keep] - h_expected[keep]) / np.abs(h_expected[keep]) / standard_error
    rel = np.abs(est.response[keep] - h_true[keep]) / np.abs(h_true[keep])
    bias = np.abs(h_expected[keep] - h_true[keep]) / np.abs(h_true[keep])
    rms_z = float(np.sqrt(np.mean(z**2)))
    print(f"H1 vs freqz (|H| >= 0.1, {keep.sum()} bins, {est.segments} segments): max rel err {rel.max():.2e}, "
          f"bias {bias.max():.2e}, standard error up to {standard_error.max():.2e}; rms of err/standard error "
          f"{rms_z:.2f}, max {z.max():.2f}")
    assert 0.7 < rms_z < 1.4


def test_coherence_of_noisy_output_matches_theory() -> None:
    # y = B x + n with unit white x and white n: coherence |B|^2 / (|B|^2 + s^2), and the mean absolute
    # deviation of the estimate about it is sqrt(2/pi) sqrt(2 g) (1 - g) / sqrt(n_d) (Bendat & Piersol;
    # 50%-overlapped Hann segments: n_d = S / 1.056). Averaged over ~500 bins, within 15%.
    fs, n, nperseg, s = 1000.0, 500000, 1000, 0.5
    b = np.array([0.4, 0.3, 0.2])
    rng = np.random.default_rng(2)
    x = rng.standard_normal(n)
    y = signal.lfilter(b, [1.0], x) + s * rng.standard_normal(n)
    est = analysis.transfer_function(x, y, fs, nperseg)
    _, h = signal.freqz(b, [1.0], worN=est.frequencies, fs=fs)
    g = np.abs(h) ** 2 / (np.abs(h) ** 2 + s**2)
    inner = slice(1, -1)
    n_d = est.segments / 1.056
    predicted = np.mean(np.sqrt(2 / np.pi) * np.sqrt(2 * g[inner]) * (1 - g[inner]) / math.sqrt(n_d))
    measured = np.mean(np.abs(est.coherence[inner] - g[inner]))
    print(f"coherence: mean |C - g| {measured:.4g}, predicted {predicted:.4g}")
    assert abs(measured / predicted - 1.0) < 0.15


def test_frequency_band() -> None:
    f = np.arange(0.0, 50.5, 0.5)
    sl = analysis.frequency_band(f, 8.0, 12.0)
    assert isinstance(sl, slice)
    np.testing.assert_array_equal(f[sl], np.arange(8.0, 12.5, 0.5))
    x = RNG.standard_normal(8000)
    est = analysis.transfer_function(x, 2.0 * x, 100.0, 200)
    band = est.band(8.0, 12.0)
    np.testing.assert_array_equal(band.frequencies, np.arange(8.0, 12.5, 0.5))
    np.testing.assert_allclose(band.response, 2.0, rtol=1e-14)
    with pytest.raises(ValueError, match=r"^f_lo: no frequency bin lies in \[8.1, 8.2\] Hz \(bins every 0.5 Hz"):
        analysis.frequency_band(f, 8.1, 8.2)
    with pytest.raises(ValueError, match=r"^f_hi: .*inverted"):
        est.band(12.0, 8.0)


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda x: analysis.welch(x, 100.0, 2000), r"^nperseg: 2000 samples per segment but the record has only 1000"),
        (lambda x: analysis.welch(x, 100.0, 1), r"^nperseg: a segment needs at least 2 samples"),
        (lambda x: analysis.welch(x, 100.0, 100, noverlap=100), r"^noverlap: the overlap must be in \[0, nperseg\)"),
        (lambda x: analysis.welch(x, 100.0, 100, nfft=50), r"^nfft: the DFT length must be >= nperseg"),
        (lambda x: analysis.welch(x, -1.0, 100), r"^fs: the sample rate must be"),
        (lambda x: analysis.welch(x, 100.0, 100, detrend="mean"), r"^detrend: must be 'constant', 'linear' or 'none'"),
        (lambda x: analysis.welch(np.ones((10, 10, 10)), 100.0, 5), r"^x: expected a 1-D array .* got 3-D"),
        (lambda x: analysis.csd(x, x[:-1], 100.0, 100), r"^y: has 999 samples but x has 1000"),
        (lambda x: analysis.csd(np.ones((1000, 2)), np.ones((1000, 3)), 100.0, 100), r"^x: has 2 columns"),
    ],
)
def test_spectral_errors_name_the_argument(call, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call(RNG.standard_normal(1000))


def test_non_finite_sample_is_named() -> None:
    x = RNG.standard_normal(1000)
    x[123] = np.nan
    with pytest.raises(ValueError, match=r"^x: sample 123 of column 0 is nan"):
        analysis.welch(x, 100.0, 100)
    with pytest.raises(ValueError, match=r"^y: sample 123 of column 0 is nan"):
        analysis.transfer_function(np.ones(1000), x, 100.0, 100)


# --------------------------------------------------------------------------- eq. (14)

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
    np.testing.assert_allclose(g.singular_values[0], np.linalg.svd(G, compute_uv=False), rtol=1e-9,
                               atol=1e-12 * np.abs(G).max())
    cosine = np.abs(G) / np.sqrt(np.outer(np.diag(G), np.diag(G)))
    np.testing.assert_allclose(g.angle_deg[0], np.degrees(np.arccos(np.minimum(cosine, 1.0))), atol=1e-9)
    # The steady-state phase lead of s/(s + cbar) at 10 Hz is the angle between the K and M columns.
    expected = math.degrees(math.atan(cbar / (2 * np.pi * 10.0)))
    np.testing.assert_allclose(g.angle_between("k", "m"), expected, atol=0.05)
    np.testing.assert_allclose(g.gram[0][3, 3], 2.0, rtol=1e-12)  # sgn^2 over 2 s: the paper's 2.0000
    print(f"10 Hz sine: angle(k, m) {g.angle_between('k', 'm')[0]:.3f} deg (atan(cbar/w) = {expected:.3f}); "
          f"singular values {np.array2string(g.singular_values[0], precision=3)}")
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
    print(f"broadband 3-12 Hz: angle(k, m) {long.angle_between('k', 'm')[0]:.2f} deg over 90 s (predicted "
          f"{predicted:.2f}); 2-s windows: correlation condition number {short.correlation_condition_number.min():.3g}"
          f"..{short.correlation_condition_number.max():.3g}, smallest correlation singular value "
          f"{short.correlation_singular_values[:, -1].min():.3g}")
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


# --------------------------------------------------------------------------- settling, rms, tones

def test_settling_time_against_its_definition() -> None:
    fs, te = 500.0, 1.0
    t = np.arange(3000) / fs
    y = np.where(t < te, 0.0, 2.0 + 0.8 * np.exp(-(t - te) / 0.25) * np.cos(9.0 * t))
    s = analysis.settling_time(y, fs, te, reference=2.0, atol=0.02)
    assert isinstance(s, analysis.Settling)
    outside = np.nonzero((np.abs(y - 2.0) > 0.02) & (t >= te))[0]
    assert s.settled and s.settled_at == pytest.approx(t[outside[-1] + 1], abs=1e-12)
    assert s.time == pytest.approx(s.settled_at - te, abs=1e-12)
    assert s.peak_deviation == pytest.approx(np.max(np.abs(y[t >= te] - 2.0)), abs=1e-15)
    # Final value as reference (mean of the last 1 s), relative band, and one result per column.
    both = analysis.settling_time(np.column_stack([y, -y]), fs, te, final_window=1.0, rtol=0.01)
    assert isinstance(both, list) and len(both) == 2
    assert both[1].reference == pytest.approx(-np.mean(y[-500:]), rel=1e-15)
    assert both[0].band == pytest.approx(0.01 * abs(both[0].reference), rel=1e-15)
    assert analysis.final_value(y, fs, 1.0) == pytest.approx(np.mean(y[-500:]), rel=1e-15)
    np.testing.assert_allclose(analysis.settling_time(np.column_stack([y, y]), fs, te, reference=[2.0, 0.0],
                                                      atol=0.02)[0].time, s.time)
    with pytest.raises(ValueError, match=r"^reference: give reference="):
        analysis.settling_time(y, fs, te)
    with pytest.raises(ValueError, match=r"^event_time: the event time must lie inside the record \[0, 6\) s"):
        analysis.settling_time(y, fs, 7.0, reference=2.0, atol=0.1)
    with pytest.raises(ValueError, match=r"^atol: the band atol \+ rtol \|reference\| is 0"):
        analysis.settling_time(y, fs, te, reference=2.0)
    with pytest.raises(ValueError, match=r"^reference: expected a number or 2 values"):
        analysis.settling_time(np.column_stack([y, y]), fs, te, reference=[1.0, 2.0, 3.0], atol=0.1)


def test_windowed_rms_and_rms_settling() -> None:
    fs = 1000.0
    t = np.arange(10000) / fs
    v_target = np.sin(2 * np.pi * 3.0 * t)
    v = v_target + np.where(t < 4.0, 0.5, 0.02) * RNG.standard_normal(t.size)
    w = analysis.windowed_rms(v, fs, 0.5, reference=v_target)
    assert w.rms.shape == (20,)
    np.testing.assert_allclose(w.rms, np.sqrt(np.mean((v - v_target).reshape(20, 500) ** 2, axis=1)), rtol=1e-13)
    np.testing.assert_allclose(w.t_first, np.arange(20) * 0.5, atol=1e-12)
    w2 = analysis.windowed_rms(np.column_stack([v, v]), fs, 1.0, start=2.0, step=0.25, count=3)
    np.testing.assert_allclose(w2.t_first, [2.0, 2.25, 2.5])
    np.testing.assert_allclose(w2.rms[1, 0], np.sqrt(np.mean(v[2250:3250] ** 2)), rtol=1e-13)
    # The error rms falls from ~0.5 to ~0.02 at t = 4 s: with 0.5-s windows every 0.1 s from 1 s the
    # first window that stays below 0.1 starts at 4.0 s and ends at 4.5 s.
    r = analysis.rms_settling_time(v, fs, 1.0, 0.5, 0.1, reference=v_target, step=0.1)
    assert isinstance(r, analysis.RmsSettling)
    assert r.settled and r.settled_at == pytest.approx(4.5, abs=1e-9) and r.time == pytest.approx(3.5, abs=1e-9)
    assert r.final_rms == pytest.approx(0.02, rel=0.2)
    with pytest.raises(ValueError, match=r"^level: must be a finite number > 0"):
        analysis.rms_settling_time(v, fs, 1.0, 0.5, -1.0)
    with pytest.raises(ValueError, match=r"^reference: must have the shape of x"):
        analysis.windowed_rms(v, fs, 0.5, reference=v_target[:-1])


def test_phasor_is_the_least_squares_fit() -> None:
    fs = 10000.0
    t = np.arange(40000) / fs
    x = 0.7 * np.cos(2 * np.pi * 10.0 * t + 0.3) + 0.05 * RNG.standard_normal(t.size)
    rows = (t >= 1.25) & (t < 3.1)
    A = np.column_stack([np.cos(2 * np.pi * 10.0 * t[rows]), np.sin(2 * np.pi * 10.0 * t[rows])])
    (a, b), *_ = np.linalg.lstsq(A, x[rows], rcond=None)
    X = analysis.phasor(x, fs, 10.0, 1.25, 3.1)
    assert X == pytest.approx(complex(a, -b), rel=1e-10)
    assert analysis.tone_amplitude(x, fs, 10.0, 1.25, 3.1) == pytest.approx(abs(X), rel=1e-14)
    with pytest.raises(ValueError, match=r"^t_last: the window \[1, 5\) s is outside the record \[0, 4\) s"):
        analysis.tone_amplitude(x, fs, 10.0, 1.0, 5.0)
